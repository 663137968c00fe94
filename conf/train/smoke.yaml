# smoke profile of the train stage: tiny budgets; no SVR (its one-row predictions were a quarter of
# the smoke evaluate stage's free-running time under cProfile)
defaults:
  - default
  - _self_
seeds: [0]
mirror: []
epochs: 2
window_stride: 16
patience: 1
batch_size: 256
baselines: [persistence, arx, rf, mechanistic]
rf:
  n_estimators: 8
  max_depth: 8
peers: [hybrid, sindy, subnet]
hybrid:
  refine:
    iterations: 10
    horizon: 25
  epochs: 1
  horizons: [0, 10]
  simulation_epochs: 1
subnet:
  n_its: 20
  val_freq: 10
