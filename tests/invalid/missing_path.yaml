duration: 5
robot: {initial_pose: {x: 1}}
