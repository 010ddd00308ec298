# Table 1, constant gain: g = 30 and g = 40.
extends: _circle.yaml
name: circle_constant
controller: {adaptive: false}
matrix:
  controller.g_init: [30, 40]
