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
# prior, inexact on this vehicle: `experiments/mirror.py`), as their own rows `<method>+mirror`,
# never mixed into the paper's methods.
mirror: [dtcn]
baselines: [persistence, arx, svr, rf, mechanistic]
# The field's methods beside the paper's (src/auvid/models/hybrid.py, peers.py): hybrid = a least-
# squares manoeuvring model plus DTCN residuals trained for simulation (a grey box); sindy = PySINDy
# (sparse regression with control); subnet = deepSI's SUBNET encoder state-space model
peers: [hybrid, sindy, subnet]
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
hybrid:
  # The backbone of a vessel of family fossen6dof (the AUV): a reduced Abkowitz-style model in the
  # prime system (src/auvid/models/maneuvering.py), not the simulator's structure. A vessel of
  # family maneuvering (a ship) uses its own vehicle.maneuvering terms instead. gl = gL/U^2 carries
  # what does not grow with U^2 (restoring moments, a constant-rpm thrust).
  backbone:
    terms:
      u: ["1", "gl", "v*v", "w*w", "q*q", "r*r", "delta*delta", "ds*ds"]
      v: &lat ["1", "v", "r", "p", "gl*phi", "abs(v)*v", "abs(r)*r", "v*r*r", "v*v*r", "delta"]
      p: *lat
      r: *lat
      w: &vert ["1", "gl", "w", "q", "gl*theta", "abs(w)*w", "abs(q)*q", "w*q*q", "w*w*q", "ds"]
      q: *vert
    ridge: 1.0e-6
    derivative_halfwidth: 1  # forward difference: what the Euler step predicts
    min_speed_mps: 0.3
  # The backbone's least-squares coefficients refined by simulation error (output error): least
  # squares fits each acceleration to noisy differences, which biases the damping and coupling
  # terms a free run integrates; these steps shift them to lower the error of truncated free runs
  # of the backbone alone on the fit segments, each DOF's error relative to the least-squares
  # backbone's, and keep the step with the lowest such error on the early-stopping tails.
  refine:
    iterations: 150         # full-batch Adam steps (0: least squares alone)
    horizon: 100            # steps of each truncated free run (4 s)
    lr: 0.01                # a coefficient's shift is in |its LS value| + 1 % of its DOF's largest
  epochs: 8                 # one-step epochs of the residual networks
  horizons: [0, 25, 100]    # truncation lengths swept (steps; 100 = 4 s, about a zigzag half-period)
  simulation_epochs: 2
  stride: 10                # a segment every max(stride, horizon / 2) samples
  batch_size: 64
  lr_factor: 0.3
  residual_bound: 2.0       # |residual| <= 2 x the largest residual of the fit samples
  # A DOF keeps its residual where the residual lowers, averaged over the training tests' tails
  # (each test once, relative to the backbone alone), both its own DOF's free-running error and
  # all DOFs' (auvid.models.hybrid.select_residuals); elsewhere the backbone alone simulates it.
sindy:                      # src/auvid/models/peers.py SindySettings
  degree: 2                 # polynomial library of the DOFs, attitude angles and rudders
  threshold: 0.02           # STLSQ threshold on the RMS-scaled coefficients
  alpha: 1.0e-3             # ridge weight per fit sample
  max_iter: 20
  max_samples: 50000
  discrete_time: true       # fit the increment nu_{k+1} - nu_k
  unbias: false
subnet:                     # src/auvid/models/peers.py SubnetSettings (deepSI's SUBNET)
  nx: 12                    # latent state size
  lag: null                 # the encoder's past: the model window
  hidden_nodes: 64
  hidden_layers: 2
  T: 50                     # truncated simulation length of the loss (2 s)
  n_its: 1500               # Adam iterations
  batch_size: 256
  stride: 1
  val_freq: 100             # validated on the early-stopping tails' simulation every 100
  lr: 1.0e-3
  verbose: false
registry:
  register: true
  alias: champion
