# benchmark-samplers stage (src/auvid/stages/benchmark_samplers.py): the paper's Figure 9 grid.
# Every optimiser gets `budget` function evaluations on every (function, dim, variant, seed);
# `reduced` gives one optimiser a smaller grid (its ranks are taken at its own budget, against
# the others' best-so-far at that many evaluations; the table's note column says so).
# false: `auvid benchmark-samplers` writes its DVC outputs as placeholders saying why
enabled: true
functions: [F1, F2, F3, F4, F5, F6, F9, F10, F11]   # F1-F6 (Figure 9), Rastrigin, Ackley, Griewank
dims: [30]
variants: [plain, shifted-rotated]    # optimum at the box centre, and moved off it and rotated
seeds: 10                             # the same seed list (seed0 .. seed0+seeds-1) for every optimiser
seed0: 0
budget: 3030                          # population 30 x (100 iterations + the initial population)
population: 30                        # swarm population (capped at budget/4)
# cmaes: CMA-ES through the cmaes library (Optuna's CmaEsSampler defaults, without Optuna's
# per-trial overhead); Optuna's TPE runs reduced (its cost per trial at dim 30) and GP in `paper`
# only.
optimisers: [dbo, dbo-ordered, dbo-centroid, pso, woa, gwo, ssa, hho, rime, bwo, de, cmaes, random, tpe]
reduced:
  tpe: {budget: 150, seeds: 3}
n_jobs: 2
