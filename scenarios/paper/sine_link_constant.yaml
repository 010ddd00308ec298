# Table 1, constant gain, over the paper's networked link: every command arrives 0.2 s late.
extends: sine_constant.yaml
name: sine_link_constant
group: table1_sine_link
disturbances:
  - {type: link, latency: 0.2}
