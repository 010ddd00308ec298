# The product's showcase. For now the paper's circle on ground truth; the sensor models add encoder
# drift and the odometry estimator to it (same name, same command).
name: circle_drift
seed: 7
duration: 25
robot:
  initial_pose: {x: 1.4, y: -0.3, theta: 1.0}
path:
  type: circle
  radius: 1.0
  period: 20
controller:
  adaptive: true
  g_init: 30
  mu: 0.3
