# evaluate stage settings (see src/auvid/stages/evaluate.py)
methods: [dbo-dtcn, dtcn, persistence, arx, svr, rf, mechanistic]
reference: denoised        # score against: denoised (the training data's kind) | truth
modes: [one-step, free-running]
figures: true
num_threads: 1             # torch threads (free-running steps a batch of 3 rows)
improvement_pairs:         # "a over b" improvement rates (Table 6 bottom); missing methods skipped
  - [dbo-dtcn, dtcn]
  - [dbo-dtcn, rf]
  - [dbo-dtcn, svr]
  - [dtcn, rf]
  - [dtcn, svr]
  - [dtcn, persistence]
  - [dtcn, mechanistic]
