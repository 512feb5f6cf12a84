# A compact two-link arm with a small tool (a handling arm on a mobile base, or a compact
# loader's lift arm) guarded by a certified safety scanner, an OMRON OS32C: every field,
# margin and measurement supplement included, stays within the OS32C's 3 m protective
# range (catalog: unconfirmed (?)), so the build proves fields the scanner can hold, and
# `fieldc export` hands them to the OS32C Configuration Tool (zone files) or any CAD tool.
name: compact_arm_os32c
arm:
  base: [0.0, 0.0]
  joints:
    - name: lift
      range: [-15, 60]
      step: 5.0
      max_speed: 20
      link: {length: 1.0, width: 0.22}
    - name: reach
      range: [-120, -10]
      step: 10.0
      max_speed: 30
      link: {length: 0.8, width: 0.18}
    - name: tool
      range: [-90, 30]
      step: 30.0
      max_speed: 45
      link:
        length: 0.3
        outline: [[0, -0.08], [0.3, -0.05], [0.3, 0.05], [0, 0.08]]
scanner:
  model: OS32C
  # behind and above the first joint; its blind sector points backwards, away from the arm
  position: [-0.35, 0.45]
  rotation: -90
  resolution: 0.4
  selection: inputs   # zone sets by the OS32C's 8 static inputs (catalog: case_inputs)
fields:
  count: 12
  margin: 0.15        # measurement_error defaults to the OS32C's supplement (100 mm (?))
  tolerance: 0.02
switching:
  latency: 0.08       # the OS32C's zone-set switch plus the controller's cycle (?)
