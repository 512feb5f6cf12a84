# A small two-link arm beside an LMS111: a quick real build for the upload tests.
name: sick_tiny
arm:
  joints:
    - name: boom
      range: [0, 40]
      step: 10.0
      link: {length: 1.5, width: 0.3}
    - name: arm
      range: [-90, -50]
      step: 20.0
      link: {length: 1.0, width: 0.2}
scanner:
  model: LMS111
  position: [-0.6, 0.9]
  rotation: -90
  resolution: 0.5
fields:
  count: 3
  margin: 0.2
