name: clock33
duration: 5
physics_hz: 33
path: {type: line}
