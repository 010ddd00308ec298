name: bad name!
duration: -1
robot:
  color: chartreuse
  initial_pose: {x: 0, y: 0, theta: north}
path: {type: figure_eight, size: 0}
controller: {zeta: 1.5, g_init: 300, derivative: numeric}
speed_profile: {type: ramp}
