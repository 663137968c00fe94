# The manoeuvring tests of Mei et al. 2024: the 11 training tests of Table 4 and the validation set of
# Sec. 5.2 (10/10 HZZ, 10/10 VZZ, 20 deg turning). Angles in deg; rudder_deg is signed (the first
# rudder of a zigzag, the constant rudder of a turn), check_deg is the heading (hzz) or pitch (vzz)
# check angle. duration_full_s is the paper's duration for its 70.2 m hull at 10 kn; the simulation
# scales it by `time_scaling` and extends a test where needed so that a zigzag shows
# simulate.min_reversals reversals and a turn reaches simulate.min_heading_change_deg (a steady turn).
# Give duration_s instead to set an absolute model-scale duration for a test.
full_scale:
  length_m: 70.2      # Table 3, L_oa
  speed_kn: 10.0      # Sec. 5.1, full-scale speed
# body_lengths: same t U / L (same number of body lengths travelled, the usual non-dimensional
# manoeuvring time): REMUS 100 (1.33 m, 1.5 m/s) runs 0.065 x the paper's durations and its fins
# move 1/0.065 x faster than the paper's 7.11 deg/s. froude: t ~ sqrt(L). absolute: as given.
time_scaling: body_lengths
sample_rate_hz: 25    # Table 4
tests:
  # Table 4 - training
  - {name: hzz_m10_m10, kind: hzz, split: train, rudder_deg: -10, check_deg: 10, duration_full_s: 178}
  - {name: hzz_20_20, kind: hzz, split: train, rudder_deg: 20, check_deg: 20, duration_full_s: 229}
  - {name: vzz_10_5, kind: vzz, split: train, rudder_deg: 10, check_deg: 5, duration_full_s: 161}
  - {name: vzz_20_10, kind: vzz, split: train, rudder_deg: 20, check_deg: 10, duration_full_s: 197}
  - {name: turn_m5, kind: turning, split: train, rudder_deg: -5, duration_full_s: 68}
  - {name: turn_5, kind: turning, split: train, rudder_deg: 5, duration_full_s: 104}
  - {name: turn_m10, kind: turning, split: train, rudder_deg: -10, duration_full_s: 62}
  - {name: turn_10, kind: turning, split: train, rudder_deg: 10, duration_full_s: 72}
  - {name: turn_m15, kind: turning, split: train, rudder_deg: -15, duration_full_s: 120}
  - {name: turn_15, kind: turning, split: train, rudder_deg: 15, duration_full_s: 241}
  - {name: turn_m20, kind: turning, split: train, rudder_deg: -20, duration_full_s: 148}
  # Sec. 5.2 - validation. The HZZ runs 178 s (Sec. 5.4); the VZZ and turn durations are not given
  # and are taken from the training tests of the same kind (vzz_20_10, turn_m20).
  - {name: hzz_10_10, kind: hzz, split: validation, rudder_deg: 10, check_deg: 10, duration_full_s: 178}
  - {name: vzz_10_10, kind: vzz, split: validation, rudder_deg: 10, check_deg: 10, duration_full_s: 197}
  - {name: turn_20, kind: turning, split: validation, rudder_deg: 20, duration_full_s: 148}
# Tests appended to `tests` (same keys); the default profile adds vertical-plane ones (default.yaml).
extra_tests: []
