duration: 5
physics_hz: 240
path: {type: line}
controller: {Ts: 0.05}
robot:
  sensors: {fix: {rate: 3.3}}
