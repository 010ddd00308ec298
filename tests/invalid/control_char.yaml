name: ctrl
duration: 5
path: {type: line}
