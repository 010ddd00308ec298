# Every sensor fault at once, fixes missing 51 of 60 s: issue 13's severe case (tests/test_consistency.py,
# tests/test_closed_loop.py). runner tests/scenarios/severe_faults.yaml --seeds 30 --no-video
name: severe_faults
duration: 60
robot:
  sensors:
    encoders:
      ticks_per_rev: 48           # 6.5 mm per tick: a 0.1 s reading spans about 5 ticks
      tick_noise: 1.0
      missed_tick_prob: 0.05
      scale_error: [0.04, -0.03]
      scale_error_std: 0.02
      drift: 0.01                 # the scales walk by ~8 % in 60 s
      track_width_error: 0.05
    gyro: {noise: 0.02, bias: 0.15, bias_walk: 0.005}
    fix: {rate: 1, noise: 0.05, latency: 1.5, dropout_prob: 0.3, dropout_windows: [[5, 28], [30, 58]]}
  estimator: {type: ekf, estimate_gyro_bias: true, estimate_wheel_scale: true, estimate_track_width: true}
path: {type: circle, radius: 1.0, period: 20}
