# follow stage: 3D LOS guidance + PID heading/pitch path following of the planned route through
# currents (Mei et al. 2024, Sec. 6.2; see src/auvid/stages/follow.py and src/auvid/control/).
# false: `auvid follow` writes its DVC outputs as placeholders saying why, the report says so
enabled: true
plants: [learned, physics]   # learned = identified ensemble from paths.models (skipped when absent)
require_learned: false       # true: a missing ensemble is an error instead of a skip
learned_method: dbo-dtcn     # dbo-dtcn | dtcn: the ensemble sailed as plant "learned"
# more ensembles from paths.models under the same controller, each sailed as plant
# "learned-<method>" with guidance.compare (the untuned DTCN: does tuning help closed-loop use?)
compare_methods: [dtcn]
seeds: null                  # the trained seeds whose ensembles sail (null: every one of train.seeds)
# guidance variants per plant: los = pure LOS (the paper), ilos = integral LOS (Borhaug et al. 2008).
# The learned plant costs far more per step than the physics plant (benchmarks/README.md, path
# following).
guidance:
  learned: [los]             # paper profile: [los, ilos]
  physics: [los, ilos]
  compare: [los]             # the compare_methods plants
currents:
  speeds_kn: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]   # paper Sec. 6.2.4
  direction_deg: 135.0       # paper Sec. 6.2.4
  convention: from           # from: the current comes from direction_deg; towards: flows to it
los:
  mode: lookahead            # lookahead | enclosure (circle of radius R_LOS, Figure 22 / Eq. 28)
  lookahead_m: 10.0          # Delta, about 7.5 REMUS lengths (1.33 m)
  lookahead_vertical_m: null # null: lookahead_m
  radius_m: 12.0             # R_LOS of the enclosure mode
  acceptance_radius_m: 5.0   # waypoint switching and goal test
  kappa: 1.0                 # integral LOS gain sigma, horizontal and vertical
  reset_integral_on_switch: true
  max_pitch_deg: 30.0        # desired pitch is clipped to +-this
autopilot:
  heading: {kp: 1.0, ki: 0.0, kd: 1.5}   # paper Sec. 6.2.4; delta1 [rad] per heading error [rad]
  pitch: {kp: 2.0, ki: 0.5, kd: 1.5}     # paper Sec. 6.2.4; delta2 [rad] per pitch error [rad]
  anti_windup: clamp         # clamp | back-calculation | none
  tracking_time_s: null      # back-calculation T_t; null: sqrt(T_i T_d)
  signs: auto                # auto: probed on the physics plant; or [heading_sign, pitch_sign]
  max_deg: null              # fin saturation; null: vehicle.actuators.max_deg
  rate_limit_deg_s: null     # fin rate limit; null: the physics plant's
initial:
  velocity_ratio: null       # null: the trimmed straight run; or [u v w] / vehicle.cruise_speed_mps
  heading_deg: null          # null: along the first leg (the paper's 68.5 deg is its first leg)
num_threads: 2               # torch threads of the learned plant (36 rows per step by default; on an
                             # idle 2-core machine 2 threads were 7-40 % faster: benchmarks/follow.py
                             # --stage; where the cores are shared, 1)
max_step_s: 0.04             # RK4 step of the physics plant (one per 25 Hz sample; simulate uses 0.02)
propeller_rps: null          # null: trimmed to vehicle.cruise_speed_mps (paper: 3.86 rps, its vehicle)
time_limit_s: null           # null: time_limit_factor * route length / cruise speed + 60 s
time_limit_factor: 2.0
feasibility: flag            # flag: run and report route problems; error: refuse the route
turning_radius_m: null       # null: measured on the physics plant at full rudder
depth_limits_m: [0.5, 100.0] # REMUS 100 is rated to 100 m
glide_hold_s: 20.0           # full stern plane held this long on the physics plant to measure the
                             # steepest steady dive and climb; steeper legs are route problems (null: skip)
save_every: 5                # keep every 5th sample of the time series (25 Hz -> 5 Hz) in paths.following
