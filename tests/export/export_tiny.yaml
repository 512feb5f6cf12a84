# A small two-link arm beside an OMRON OS32C, within its 3 m protective range: a quick
# real build for the export tests.
name: export_tiny
arm:
  joints:
    - name: lift
      range: [0, 40]
      step: 10.0
      link: {length: 1.2, width: 0.25}
    - name: reach
      range: [-90, -50]
      step: 20.0
      link: {length: 0.8, width: 0.2}
scanner:
  model: OS32C
  position: [-0.4, 0.6]
  rotation: -90
  resolution: 0.4
  selection: inputs
fields:
  count: 3
  margin: 0.15
