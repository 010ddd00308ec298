# The product's showcase: two robots on the paper's circle with the same kind of drifting encoders.
# `odometry` knows only its dead-reckoned encoders: it tracks its belief and drifts off the real
# path. `ekf` fuses the same kind of encoders with a biased gyro and 1 Hz position fixes that arrive
# 0.2 s late (and sometimes not at all): it stays on its path. Each robot's calibration errors are
# drawn per seed from the spreads below (the `*_std`), which is all the EKF knows of them: run it
# with `--seeds 30` to get the Monte Carlo consistency report of the EKF (docs/explanation/ekf.md, "Monte Carlo consistency").
name: circle_drift
seed: 7
duration: 60
robots:
  - name: odometry
    color: orange
    initial_pose: {x: -0.6, y: -0.3, theta: 1.0}
    path: {type: circle, radius: 1.0, period: 20, origin: [-2.0, 0.0]}
    sensors:
      encoders: &drifting_encoders
        ticks_per_rev: 1024
        tick_noise: 0.5              # ticks, std dev
        missed_tick_prob: 0.001
        scale_error_std: 0.01        # each wheel counts ~1 % fast or slow (drawn per seed)
        drift: 0.001                 # scale-factor random walk, 1/sqrt(s)
        track_width_error_std: 0.02  # the odometry model's track is ~2 % off (drawn per seed)
    estimator: odometry
    criteria:                        # what the scenario shows: dead reckoning drifts off the path
      rms_position_error: {min: 0.3}     # m (now 0.62)
      final_position_error: {min: 0.5}   # m (now 1.13)
  - name: ekf
    color: blue
    initial_pose: {x: 3.4, y: -0.3, theta: 1.0}
    path: {type: circle, radius: 1.0, period: 20, origin: [2.0, 0.0]}
    sensors:
      encoders: *drifting_encoders
      gyro: {noise: 0.005, bias_std: 0.01, bias_walk: 0.0005}          # rad/s, at the control rate
      fix: {rate: 1, noise: 0.02, latency: 0.2, dropout_prob: 0.1}     # Hz, m, s
    estimator:
      type: ekf
      estimate_gyro_bias: true
      estimate_wheel_scale: true
      estimate_track_width: true
    criteria:                        # ... and the EKF on the same encoders stays on it
      rms_position_error: {max: 0.08}       # m (now 0.057: the approach from 0.5 m off)
      final_position_error: {max: 0.03}     # m (now 0.008)
      final_estimation_error: {max: 0.03}   # m (now 0.008)
criteria:
  min_robot_distance: {min: 1.0}     # m: two circles 4 m apart (now 3.0)
