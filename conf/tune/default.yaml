# tune stage settings (src/auvid/stages/tune.py, src/auvid/tuning/settings.py TuneSettings)
dofs: [u, v, w, p, q, r]
samplers: [dbo, tpe, cmaes, random]   # the HPO comparison: every sampler on every DOF, same budget
sampler: dbo                          # the sampler whose best values feed `auvid train`
only_dof: null                        # work on one DOF's studies only: e.g. u
only_sampler: null                    # ... and one sampler's: e.g. dbo
# One study per (sampler, DOF, seed of train.seeds), each with this budget (COMPLETE + PRUNED +
# FAIL): 40 = DBO's initial population of 4 + 9 generations.
n_trials: 40
population: 4                         # DBO population (paper: 4); generations = n_trials / population - 1
# Trials run in rounds: each study proposes up to `batch` trials (a DBO study: the free beetles of
# its current phase), the round's trials of all studies are trained together as stacked networks
# of up to `stack` models, then told in trial order (deterministic).
batch: 4
stack: 24
# A trial's training budget (the tuning fidelity): epochs (null: train.epochs) on every
# `window_stride`-th fit and early-stopping window. Chosen so the default study's 2,880 trials fit
# its time budget on 2 cores (the tune stage's wall time: benchmarks/README.md).
epochs: 1
window_stride: 32
# A successive-halving schedule instead (Li et al. 2018; Optuna's SuccessiveHalvingPruner): every
# trial trains at rungs[0]; after each rung a trial goes on only if its score is in the best
# 1/`reduction` of the study's scores at that rung so far, and is stopped (PRUNED) otherwise.
# Each rung is {epochs, window_stride} (null: train.epochs / train.window_stride), so a last rung
# {epochs: null, window_stride: null} is the final training's budget. [] : the single rung
# `epochs` / `window_stride` above. conf/tune/halving.yaml is a preset; its cost: docs/experiments.md.
rungs: []
reduction: 4
# What a trial is scored by (never the validation manoeuvres): free_run = RMSE of the DOF's model
# fed back its own predictions (the other inputs from the data) over whole held-out training tests
# (at most `horizon` steps), which the trials are trained without, / RMSE of holding the first
# value; multi_step = the same over `horizon`-step segments of the early-stopping tails; one_step =
# the paper's one-step RMSE.
objective:
  kind: free_run
  horizon: 100                        # steps (4 s at 25 Hz)
  stride: 10                          # multi_step: one segment every `stride` samples
  holdout: [turn_15, hzz_m10_m10, vzz_20_10]
storage: null                         # null: sqlite:///<paths.studies>/tune.db; or an RDB URL, or journal:<file>
heartbeat_s: 60                       # a RUNNING trial silent this long is failed (killed worker)
space:                                # the paper's search space (Section 5.1)
  lr: {low: 1.0e-4, high: 1.0e-2, log: true, int: false}
  weight_decay: {low: 1.0e-4, high: 1.0e-3, log: true, int: false}
  neurons: {low: 10, high: 100, log: false, int: true}
  keys: {low: 2, high: 50, log: false, int: true}
