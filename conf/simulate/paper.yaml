# paper profile of the simulate stage: finer RK4 step and full ITTC turning circles (540 deg).
defaults:
  - default
  - _self_
max_step_s: 0.01
min_heading_change_deg: 540
