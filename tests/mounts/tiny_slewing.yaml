# A small two-link slewing arm with a scanner on each side (docs/slewing.md): quick to
# build and to search. The tests of fieldc mounts on slewing machines search it.
name: tiny_slewing
arm:
  joints:
    - name: boom
      range: [0, 50]
      step: 12.5
      max_speed: 8
      link: {length: 2.0, width: 0.3, lateral: [-0.3, 0.3]}
    - name: stick
      range: [-80, -20]
      step: 20.0
      max_speed: 10
      link: {length: 1.4, width: 0.25, lateral: [-0.3, 0.3]}
slew:
  axis: [-0.4, 0]
  max_speed: 30
  deceleration: 20
  reaction: 0.1
scanners:
  - name: left
    model: LMS111
    position: [-0.6, 0.9]
    rotation: -90
    resolution: 0.5
    offset: 0.9
    response_time: 0.08
  - name: right
    model: LMS111
    position: [-0.6, 0.9]
    rotation: -90
    resolution: 0.5
    offset: -1.2
    response_time: 0.08
fields:
  count: 2
  margin: 0.1
  tolerance: 0.05
switching:
  latency: 0.05
mounts:
  scanner: right
  position:
    x: [-0.8, -0.6]
    y: [0.9]
  offset: [-0.3, -0.9, -1.5, 0.9]
