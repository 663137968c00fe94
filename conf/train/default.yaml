# train stage settings (see src/auvid/stages/train.py)
dofs: [u, v, w, p, q, r]
max_epochs: 10            # cap on model.epochs for this profile (paper: 500)
patience: 3               # early stopping on the early-stopping split
window_stride: 4          # every 4th fit window: 12 DTCNs in ~4 min on 2 cores (paper: 1)
batch_size: 128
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
