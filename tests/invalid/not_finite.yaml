name: nan
duration: .inf
physics_hz: .nan
path: {type: circle, period: .inf}
robot: {initial_pose: {x: .nan, theta: -.inf}}
