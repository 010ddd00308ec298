# The product's showcase: the paper's circle, but the controller only knows dead-reckoned odometry
# and the encoders drift. The robot tracks its *belief* perfectly and drifts off the real path.
name: circle_drift
seed: 7
duration: 60
robot:
  initial_pose: {x: 1.4, y: -0.3, theta: 1.0}
  sensors:
    encoders:
      ticks_per_rev: 1024
      tick_noise: 0.5              # ticks, std dev
      missed_tick_prob: 0.001
      scale_error: [0.01, -0.01]   # left wheel counts 1 % fast, right 1 % slow
      drift: 0.001                 # scale-factor random walk, 1/sqrt(s)
      track_width_error: 0.02      # the odometry model's track is 2 % too wide
  estimator: odometry
path:
  type: circle
  radius: 1.0
  period: 20
controller:
  adaptive: true
  g_init: 30
  mu: 0.3
