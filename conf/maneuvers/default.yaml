# Default manoeuvres: the paper's tests (paper.yaml: Table 4 training, Sec. 5.2 validation) plus
# vertical-plane training tests beyond the paper, appended to `tests` by `auvid simulate`.
# Why: the paper's two training VZZs (10/5, 20/10) last 27 s at REMUS scale and never hold a stern
# plane long enough for the pitch to settle, so a model trained on them learns "pitch reverses soon"
# and reaches ~3 deg of steady pitch at 10 deg of stern plane where the vehicle reaches ~19 deg; the
# path-following stage then cannot dive along the route's 10 deg descent. Larger check angles let the
# pitch settle between reversals; the negative first rudders mirror the paper's two.
defaults:
  - paper
  - _self_
extra_tests:
  - {name: vzz_m10_m5, kind: vzz, split: train, rudder_deg: -10, check_deg: 5, duration_full_s: 161}
  - {name: vzz_m20_m10, kind: vzz, split: train, rudder_deg: -20, check_deg: 10, duration_full_s: 197}
  - {name: vzz_10_15, kind: vzz, split: train, rudder_deg: 10, check_deg: 15, duration_full_s: 197}
  - {name: vzz_m15_m20, kind: vzz, split: train, rudder_deg: -15, check_deg: 20, duration_full_s: 197}
  - {name: vzz_15_25, kind: vzz, split: train, rudder_deg: 15, check_deg: 25, duration_full_s: 197}
