duration: 5
path: {type: line}
disturbances:
  - {type: payload, mass: 1, robot: ghost}
