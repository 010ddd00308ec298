# Table 1, adaptive gain, over the paper's networked link: every command arrives 0.2 s late.
extends: sine_adaptive.yaml
name: sine_link_adaptive
group: table1_sine_link
disturbances:
  - {type: link, latency: 0.2}
