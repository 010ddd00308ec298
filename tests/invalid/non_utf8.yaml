name: latin1
duration: 5
path: {type: line}
robot: {name: café}
