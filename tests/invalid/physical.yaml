name: physical
duration: 0.05
path: {type: line}
video: {camera: follow, follow: lead}
disturbances:
  - {type: payload, at: 1, mass: -2.5}
  - {type: payload, at: 2, mass: -1}
  - {type: motor, zone: {center: [1, 0], size: [0.05, 2]}}
  - {type: force, at: 1, duration: 0.001, force: [1, 0, 0]}
