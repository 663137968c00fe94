# train stage settings (src/auvid/stages/train.py, src/auvid/models/settings.py TrainSettings)
dofs: [u, v, w, p, q, r]
# Replicates: every DTCN (untuned and tuned) is trained once per seed (initial weights, data
# order, dropout); tables report each seed and the median with the spread.
seeds: [0, 1, 2]
epochs: 20                # Table 2 says 500; this profile's budget on 2 cores (paper profile: 500)
# Early stopping on the one-step early-stopping split. That loss is flat and noisy (sensor noise
# dominates it), and stopping on it stopped u at its first epoch with a model that drifts in
# free-running simulation; at this budget all epochs run and the best epoch is kept.
patience: 20
window_stride: 4          # every 4th fit window (neighbouring windows at 25 Hz are near copies)
batch_size: 128
early_stopping_fraction: 0.15   # last 15 % of every training test
envelope_margin: 0.5      # the plant refuses states beyond data range +- 50 % of the range
num_threads: 2            # torch threads of the stacked training
# Which epoch's weights each DTCN keeps (beyond the paper): one_step = the lowest one-step
# early-stopping loss (the paper's early stopping); rollout = the lowest error of `horizon`-step
# rollouts of the DOF's model fed back its own predictions over the early-stopping tails (one
# segment every `stride` samples). Training is one-step either way; a run of one epoch has nothing
# to choose and validates one step.
select:
  kind: one_step
  horizon: 100
  stride: 10
# Training for simulation (beyond the paper; src/auvid/models/rollout.py): after the one-step
# epochs, multiple shooting on short rollouts from data-initialised windows, the horizon growing
# from horizon_start to horizon over the epochs. mode: none (the paper's one-step training),
# dof (each DOF's model fed back its own predictions), ensemble (the six models fed back together).
simulation:
  mode: none
  epochs: 4
  horizon: 25             # steps (1 s at 25 Hz)
  horizon_start: 5
  stride: 10              # one segment every 10 samples
  batch_size: 64
  lr_factor: 0.3          # learning rate = tuned/default lr x this
  patience: 4
# Methods also trained on the training tests plus their port/starboard mirror images (a physics
# prior, inexact on this vehicle: `benchmarks/mirror.py`), as their own rows `<method>+mirror`,
# never mixed into the paper's methods.
mirror: [dtcn]
baselines: [persistence, arx, svr, rf, mechanistic]
history: 3                # last samples of the window given to SVR/RF/ARX (flattened)
svr:
  max_samples: 2000       # SVR training is O(n^2): a seeded random subsample of the fit windows
  C: 3.0
  epsilon: 0.01           # in target standard deviations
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
