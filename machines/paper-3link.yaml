# The 3-joint arm of the paper's Fig. 8: a planar chain of three links from the first
# arm joint (black dot, the origin) and a laser scanner (red dot) behind and above it.
# The paper gives no numbers; these are a small excavator-like arm in metres, degrees.
name: paper_3link
arm:
  base: [0.0, 0.0]
  joints:
    - name: boom
      range: [-10, 80]
      step: 2.0
      link: {length: 2.0, width: 0.3}
    - name: arm
      range: [-130, -20]
      step: 4.0
      link: {length: 1.6, width: 0.25}
    - name: tool
      range: [-110, 30]
      step: 10.0
      link: {length: 0.8, width: 0.2}
scanner:
  model: LMS111
  # behind and above the first joint, as the red dot in Fig. 8; its blind sector points
  # backwards, away from the arm.
  position: [-0.6, 0.9]
  rotation: -90
  resolution: 0.5
fields:
  count: 10
  margin: 0.2
