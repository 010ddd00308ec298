name: typed
duration: '5'
seed: true
seeds: 2.0
figures: 1
path: {type: line, speed: '0.3', origin: [0, false]}
