duration: 5
robots:
  - name: a
    path: {type: line}
  - name: b
    path: {type: line}
    sensors:
      encoders: {ticks_per_rev: -5}
