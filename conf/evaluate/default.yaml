# evaluate stage settings (see src/auvid/stages/evaluate.py)
methods: [dbo-dtcn, dtcn, dtcn+mirror, hybrid, subnet, sindy, persistence, arx, svr, rf,
          mechanistic]
# Validation tests are sailed with the logged rudders; a rudder beyond a method's training range is
# flagged (rudder_excess_deg), not changed. true: saturate it at that range instead.
saturate_rudders: false
# Score against: denoised (the kind of data the models were trained on) and, where a truth dataset
# exists (simulated data), the clean truth. The first one is used for figures and Table 7. The
# denoised reference still holds residual sensor noise: against it even the truth scores free-running
# R2 of only 0.75 on u in hzz_10_10 and 0.69 on v in turn_20 (see the report).
references: [denoised, truth]
modes: [one-step, free-running]
figures: true
num_threads: 1             # torch threads (free-running steps a batch of 3 rows)
improvement_pairs:         # "a over b" improvement rates (Table 6 bottom); missing methods skipped
  - [dbo-dtcn, dtcn]
  - [dtcn+mirror, dtcn]
  - [dbo-dtcn, rf]
  - [dbo-dtcn, svr]
  - [dtcn, rf]
  - [dtcn, svr]
  - [dtcn, persistence]
  - [dtcn, mechanistic]
