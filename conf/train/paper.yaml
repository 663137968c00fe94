# paper profile of the train stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
max_epochs: 500
window_stride: 1
patience: 30
svr:
  max_samples: 6000
rf:
  n_estimators: 200
  max_depth: null
  max_samples: null
