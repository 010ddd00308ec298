name: ekf
duration: 5
path: {type: line}
robot:
  estimator: {type: ekf, initial_position_std: 0, initial_heading_std: 0}
