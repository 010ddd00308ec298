name: v1
seed: 3
duration: 1.0
robot:
  initial_pose: {x: 1.0, y: 0.0, theta: 1.5707963}
path: {type: circle, radius: 1.0, period: 20}
disturbances:
  - {type: push, at: 0.5, impulse: [0.0, 1.0, 0.0]}
video: {enabled: false}
figures: false
