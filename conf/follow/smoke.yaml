# smoke profile of the follow stage: two currents, pure LOS only, the first 10 s of the route
defaults:
  - default
  - _self_
guidance:
  learned: [los]
  physics: [los]
currents:
  speeds_kn: [0.0, 0.5]
time_limit_s: 10.0
glide_hold_s: 10.0
