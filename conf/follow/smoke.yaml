# smoke profile of the follow stage: two currents, pure LOS only, a short time limit
defaults:
  - default
  - _self_
guidance:
  learned: [los]
  physics: [los]
currents:
  speeds_kn: [0.0, 0.5]
time_limit_s: 30.0
