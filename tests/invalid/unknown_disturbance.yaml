duration: 5
path: {type: line}
disturbances:
  - {type: earthquake, at: 2}
  - {type: push, at: 1, impulse: [1, 0, 0], duration: 2}
  - {type: force, force: [1, 0, 0]}
  - {type: payload, mass: 1, robot: ghost}
