# smoke profile of the tune stage: one (DOF, sampler) study of 3 one-epoch trials, i.e. one entry
# of dvc.yaml's tune matrix (each entry is its own process that imports torch, Lightning and MLflow
# before its first trial: about 15 s per entry in the smoke run), and a small benchmark.
defaults:
  - default
  - _self_
dofs: [u]
samplers: [dbo]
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
