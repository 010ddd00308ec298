# Table 1, adaptive gain (eq 23): mu in {0.1, 0.3} x g_init in {30, 40}.
extends: _circle.yaml
name: circle_adaptive
group: table1_circle
controller: {adaptive: true, derivative: difference}
matrix:
  controller.mu: [0.1, 0.3]
  controller.g_init: [30, 40]
