name: cross
duration: 5
robots:
  - {name: twin, path: {type: line, speed: 0}, controller: {g_init: 500, zeta: 2}}
  - {name: twin, path: {type: line}}
disturbances:
  - {type: push, at: 1, duration: 1, impulse: [1, 0, 0], robot: nobody}
