# smoke profile of the train stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
max_epochs: 2
window_stride: 8
patience: 1
batch_size: 256
svr:
  max_samples: 300
rf:
  n_estimators: 8
  max_depth: 8
