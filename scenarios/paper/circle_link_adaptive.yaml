# Table 1, adaptive gain, over the paper's networked link: every command arrives 0.2 s late.
extends: circle_adaptive.yaml
name: circle_link_adaptive
group: table1_circle_link
disturbances:
  - {type: link, latency: 0.2}
