name: costly
duration: 100000
seeds: 1000
path: {type: line}
controller: {Ts: 0.0125}
