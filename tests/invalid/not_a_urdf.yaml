name: urdf
duration: 5
robots:
  - {name: a, urdf: data/junk.urdf, path: {type: line}}
  - {name: b, urdf: data/nowheels.urdf, path: {type: line}}
