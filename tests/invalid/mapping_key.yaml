name: key
duration: 5
path: {type: line}
? {radius: 1}
: 2
