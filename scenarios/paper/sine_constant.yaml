# Table 1, constant gain: g = 30 and g = 40.
extends: _sine.yaml
name: sine_constant
group: table1_sine
controller: {adaptive: false}
matrix:
  controller.g_init: [30, 40]
