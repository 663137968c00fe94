# A successive-halving schedule whose last rung is the final training's budget (train.epochs on
# every train.window_stride-th window): 1 epoch on those windows for every trial, 5 for the best
# quarter, the final budget for the best quarter of those. Rung budgets from the rank correlations
# of docs/experiments.md ("Do the hyperparameters matter next to the seed?"): 1 epoch on all the
# windows ranks the configurations as the full training does better than a trial of the default
# schedule (1 epoch on every 32nd window), as EcoNAS found. Its cost against the default: same page.
defaults:
  - default
  - _self_
rungs:
  - {epochs: 1, window_stride: null}
  - {epochs: 5, window_stride: null}
  - {epochs: null, window_stride: null}
reduction: 4
