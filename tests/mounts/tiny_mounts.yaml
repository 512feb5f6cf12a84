# A small, long two-link arm beside an LMS111 (20 m range): quick to build, and far
# mounts need distances beyond the range. The tests of fieldc mounts search it.
name: tiny_mounts
arm:
  joints:
    - name: boom
      range: [0, 40]
      step: 20.0
      link: {length: 6.0, width: 0.4}
    - name: stick
      range: [-90, -30]
      step: 30.0
      link: {length: 5.0, width: 0.3}
scanner:
  model: LMS111
  position: [-2.0, 2.0]   # behind and above the boom foot
  rotation: -90           # the blind sector points backwards
  resolution: 0.5
fields:
  count: 2
  margin: 0.2
  tolerance: 0.05
mounts:
  position:
    x: {from: -3.0, to: 0.0, step: 1.0}
    y: [1.0, 2.0, 3.0]
  rotation: [-90, -60]
  mirrored: [false, true]
