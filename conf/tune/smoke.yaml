# smoke profile of the tune stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
dofs: [u]
samplers: [dbo, random]
n_trials: 3
max_epochs: 1
n_jobs: 1
benchmark:
  functions: [F1, F9]
  shifted: [false, true]
  seeds: 3
  budget: 40
  optimisers: [dbo, pso, woa, ssa, rime, bwo, random, tpe, dbo-sampler]
  reduced: {}
  n_jobs: 1
