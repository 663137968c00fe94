# paper profile of the tune stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
n_trials: 404                         # population 4 x (100 generations + the initial one)
population: 4
max_epochs: 500
n_jobs: 2
benchmark:
  dims: [4, 30]
  budget: 3000
  optimisers: [dbo, pso, woa, gwo, ssa, hho, rime, bwo, de, random, tpe, cmaes, gp, dbo-sampler]
  population: 30
  reduced:
    gp: {budget: 200, functions: [F1, F5, F9], dims: [4]}
