# smoke profile of the simulate stage: shorter turns (still past the 180 deg of the tactical
# diameter), one RK4 step per sample, no figures - the whole DAG must run in < 3 min.
defaults:
  - default
  - _self_
max_step_s: 0.04
min_heading_change_deg: 200
figures: false
