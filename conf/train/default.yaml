# train stage settings (see src/auvid/stages/train.py)
dofs: [u, v, w, p, q, r]
max_epochs: 20            # cap on model.epochs for this profile (paper: 500)
# Early stopping on the one-step early-stopping split. That loss is flat and noisy (sensor noise
# dominates it), and stopping on it stopped u at its first epoch with a model that drifts in
# free-running simulation; at this budget all 20 epochs run and the best epoch is kept.
patience: 20
window_stride: 4          # every 4th fit window: 12 DTCNs in ~5-7 min on 2 cores (paper: 1)
batch_size: 128
# Multi-step fine-tuning (beyond the paper; src/auvid/models/lightning.py RolloutDTCNModule): after
# the one-step epochs each DOF's model is trained on the error of `horizon`-step self-fed rollouts
# (its own predictions fed back, the other inputs from the data), which is what free-running
# simulation needs; epochs: 0 keeps the paper's one-step training only.
rollout:
  epochs: 0
  horizon: 25             # steps (1 s at 25 Hz)
  stride: 10              # one segment every 10 samples
  patience: 3
  lr_factor: 0.3          # learning rate = tuned/default lr x this (1.0 overshot in tests)
early_stopping_fraction: 0.15   # last 15 % of every training test
envelope_margin: 0.5      # the plant refuses states beyond data range +- 50 % of the range
num_threads: 1            # torch threads (2 threads thrash when the 2 cores are shared)
tuned: data/tuned/hyperparameters.json   # written by `auvid tune`; DBO-DTCN is trained when present
baselines: [persistence, arx, svr, rf, mechanistic]
svr:
  max_samples: 2000       # SVR training is O(n^2): a seeded random subsample of the fit windows
  C: 3.0
  epsilon: 0.01           # in target standard deviations
  history: 3              # last samples of the window given to SVR/RF/ARX (flattened)
rf:
  n_estimators: 20
  max_depth: 12
  min_samples_leaf: 2
  max_samples: 0.5        # bootstrap half the windows per tree (fit time ~ samples; budget)
arx:
  alpha: 1.0e-3           # ridge penalty (scaled inputs)
mechanistic:
  alpha: 1.0e-6           # ridge penalty on standardised Fossen regressors
registry:
  register: true
  alias: champion
