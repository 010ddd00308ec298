# Table 1, constant gain: g = 30 and g = 40.
extends: _circle.yaml
name: circle_constant
group: table1_circle
controller: {adaptive: false}
matrix:
  controller.g_init: [30, 40]
