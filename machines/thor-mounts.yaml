# THOR (machines/thor.yaml) with coarser lookup steps and a mounts: section: where on
# the cabin roof should the scanner go? Run the search with
#
#   fieldc mounts machines/thor-mounts.yaml
#
# (out/thor-mounts-mounts/; docs/mounts.md). The arm, scanner and fields are thor's; the
# steps are twice thor's so that each candidate's check and a full build stay quick.
#
# Frame: the side-view plane of the arm, origin at the boom foot (the first arm joint),
# x forward (the arm's reach), y up, metres; angles in degrees, counter-clockwise.
name: thor-mounts
arm:
  base: [0.0, 0.0]
  joints:
    # Joint 0 is the boom's absolute angle; every later joint is relative to the link
    # before it (paper eq. 1). Steps are finer near the base: a longer lever arm.
    - name: boom
      range: [-20, 70]
      step: 4.0
      max_speed: 15
      link: {length: 2.9, width: 0.6}
    - name: dipper
      range: [-110, 10]
      step: 8.0
      max_speed: 20
      link: {length: 2.8, width: 0.5}
    - name: stick
      range: [-150, -30]
      step: 8.0
      max_speed: 25
      link: {length: 2.4, width: 0.4}
    - name: bucket
      range: [-170, 20]
      step: 20.0
      max_speed: 40
      link:
        length: 1.2
        # side view of the bucket in its link frame: pin at (0, 0), tooth tip at (1.2, 0),
        # the back of the bowl bulging to +y.
        outline: [[0, -0.3], [1.2, 0], [0.9, 0.7], [0.1, 0.4]]
scanner:
  model: LMS151
  # On the cabin roof, 0.9 m behind and 1.6 m above the boom foot: high enough to see
  # the boom over its whole range, far enough back that the folded stick and bucket stay
  # beyond the 0.5 m minimum range, and with the blind 90 deg sector pointing backwards.
  position: [-0.9, 1.6]
  # Device angle 90 (straight ahead of the scanner) looks along +x: plane angle = a - 90.
  rotation: -90
  mirrored: false
  resolution: 0.5
  selection: host
fields:
  count: 10           # an LMS151 evaluates 10 fields at once (LFErec)
  margin: 0.25        # metres, all around the arm
  footprint: wedge
  tolerance: 0.02
clustering:
  method: refine      # the smallest fields for the count; kmeans is the paper's grouping
  seed: 0
outside: stop
mounts:
  # 7 x 6 positions on and above the cabin roof, behind the boom foot, metres ...
  position:
    x: {from: -1.5, to: -0.3, step: 0.2}
    y: {from: 1.2, to: 2.2, step: 0.2}
  # ... times 5 rotations of the blind sector (-90: straight backwards): 210 candidates
  rotation: {from: -110, to: -70, step: 10}
  coarsen: 2          # the estimate's grid: every step above times 2
