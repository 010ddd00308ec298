# Table 1, constant gain, over the paper's networked link: every command arrives 0.2 s late.
extends: circle_constant.yaml
name: circle_link_constant
group: table1_circle_link
disturbances:
  - {type: link, latency: 0.2}
