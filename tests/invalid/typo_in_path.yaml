duration: 5
path: {type: circle, raduis: 1.0}
