name: wp
duration: 5
robots:
  - {name: zero, path: {type: waypoints, file: /dev/zero}}
  - {name: secret, path: {type: waypoints, file: data/secret.csv}}
  - {name: header, path: {type: waypoints, file: data/header_after_comment.csv}}
