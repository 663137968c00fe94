# paper profile of the follow stage: the paper's LOS form (the R_LOS circle of Figure 22 / Eq. 28)
# and its initial sway (v/u = 0.45/0.6 m/s, Sec. 6.2.4, scaled to the cruise speed)
defaults:
  - default
  - _self_
los:
  mode: enclosure
guidance:
  learned: [los, ilos]
  physics: [los, ilos]
initial:
  velocity_ratio: [1.0, 0.75, 0.0]
time_limit_factor: 3.0
