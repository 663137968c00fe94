"""The multi-fidelity schedule of the tune stage: successive halving over rungs of increasing
budget, the last one the final training's; what each sampler is told for a stopped trial."""

from __future__ import annotations

import math

import optuna
import pytest
from optuna.trial import TrialState, create_trial

from auvid.config import ConfigError, compose
from auvid.models.settings import SettingsValueError
from auvid.settings import from_section
from auvid.tuning import study as st
from auvid.tuning.hpo import RUNG_VALUES, STOPPED_AT
from auvid.tuning.objective import DTCNObjective, rung_step
from auvid.tuning.runner import run_rounds
from auvid.tuning.sampler import STOPPED_PENALTY, fitness, stopped_fitness
from auvid.tuning.settings import TuneSettings

HALVING = ["tune.rungs=[{epochs:1,window_stride:null},{epochs:5,window_stride:null},"
           "{epochs:null,window_stride:null}]"]


def tune_settings(overrides=(), **kw) -> TuneSettings:
    over = [f"tune.{k}={v}" for k, v in kw.items()]
    return from_section(TuneSettings, compose([*over, *overrides]).tune, "tune")


class ByParams(DTCNObjective):
    """The schedule of ``DTCNObjective`` over a score that needs no training: a bowl in the
    hyperparameters, plus a rung-dependent part that reorders the trials between rungs."""

    def __init__(self, n_rungs: int, reduction: int):
        super().__init__(None, None, None, None, 1, rungs=[(None, None)] * n_rungs,
                         reduction=reduction)
        self.calls: list[tuple[int, int]] = []  # (rung, trials scored)

    def score(self, items, rung=-1):
        k = rung % len(self.rungs)
        self.calls.append((k, len(items)))
        return [(math.log10(hp["lr"]) ** 2 / 10 + 0.3 * k * math.sin(hp["neurons"]),
                 {"epochs": k + 1, "one_step_rmse": 0.1}) for _, _, hp in items]


def run_scheduled(folder, sampler="random", n_trials=16, n_rungs=3, reduction=2):
    t = tune_settings(n_trials=n_trials, samplers=f"[{sampler}]", dofs="[u]", batch=4,
                      storage=f"journal:{folder / 'tune.log'}")
    hs = st.open_handles(t, [0], "test", "k0", folder)
    objective = ByParams(n_rungs, reduction)
    run_rounds(hs, objective, t.n_trials, t.batch)
    return hs[0].study, objective


def test_settings_resolve_the_rungs_against_the_train_budget_and_refuse_a_cheaper_rung():
    t = tune_settings(HALVING)
    assert t.schedule(20, 4) == [(1, 4), (5, 4), (20, 4)]
    assert tune_settings().schedule(20, 4) == [(1, 32)]  # no rungs: the single trial budget
    with pytest.raises(SettingsValueError, match=r"tune.rungs\[1\] \(epochs 1, window_stride 8\)"):
        tune_settings(["tune.rungs=[{epochs:2,window_stride:4},{epochs:1,window_stride:8}]"]
                      ).schedule(20, 4)
    with pytest.raises(ConfigError, match="tune.reduction=1: .* must be >= 2"):
        tune_settings(HALVING, reduction=1)
    # the studies' key changes with a schedule, and stays what it was without one
    from auvid.models.settings import ModelSettings, TrainSettings

    cfg = compose(["train.epochs=20", "train.window_stride=4"])
    model = from_section(ModelSettings, cfg.model, "model")
    train = from_section(TrainSettings, cfg.train, "train")
    base = st.key_parts(tune_settings(), model, train, "d")
    assert "rungs" not in base and "reduction" not in base
    assert st.key_parts(t, model, train, "d")["rungs"] == [(1, 4), (5, 4), (20, 4)]


def test_successive_halving_promotes_the_best_fraction_and_prunes_the_rest(tmp_path):
    study, objective = run_scheduled(tmp_path / "a")
    trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
    assert len(trials) == 16 and {t.state for t in trials} == {TrialState.COMPLETE,
                                                               TrialState.PRUNED}
    reached = [len(t.user_attrs[RUNG_VALUES]) for t in trials]
    # every trial trains at rung 0, fewer at each rung above (the first trials of a study are
    # promoted while they lead: Optuna's rule without a bootstrap)
    n = [sum(r > k for r in reached) for k in range(3)]
    assert n[0] == 16 and n[0] > n[1] > n[2] >= 1
    assert sum(c for k, c in objective.calls if k == 0) == 16
    assert [sum(c for k, c in objective.calls if k == j) for j in range(3)] == n
    for t in trials:
        values = t.user_attrs[RUNG_VALUES]
        if t.state == TrialState.COMPLETE:
            assert len(values) == 3 and t.value == values[-1] and STOPPED_AT not in t.user_attrs
        else:  # stopped after its last rung; Optuna gives it that rung's score as its value
            assert t.user_attrs[STOPPED_AT] == len(values) - 1 and t.value == values[-1]
            assert max(t.intermediate_values) == rung_step(len(values) - 1, 2)
    # the promotion rule, recomputed: at rung k a trial goes on while its score is within the best
    # len(competing) // reduction (at least the best) of the scores at rung k so far
    for k in range(2):
        seen = []
        for t in trials:
            values = t.user_attrs[RUNG_VALUES]
            if len(values) <= k:
                continue
            seen.append(values[k])
            cut = sorted(seen)[max(len(seen) // 2 - 1, 0)]
            assert (len(values) > k + 1) == (values[k] <= cut), (t.number, k)
    # the same commit gives the same trials
    again, _ = run_scheduled(tmp_path / "b")
    assert [(t.number, t.state, t.params, t.value) for t in again.get_trials(deepcopy=False)] == \
           [(t.number, t.state, t.params, t.value) for t in study.get_trials(deepcopy=False)]
    # the best value is a last-rung score: only completed trials count
    assert study.best_value == min(t.value for t in trials if t.state == TrialState.COMPLETE)


def test_a_stopped_beetle_ranks_behind_every_longer_trial_and_by_its_score_at_its_rung():
    dist = {"x": optuna.distributions.FloatDistribution(0, 1)}

    def trial(state, value=None, steps=None):
        return create_trial(state=state, value=value if state == TrialState.COMPLETE else None,
                            params={"x": 0.5}, distributions=dist,
                            intermediate_values=steps or {})

    complete = trial(TrialState.COMPLETE, 50.0)  # a bad final score
    late = trial(TrialState.PRUNED, steps={1: 0.1, 4: 0.2})  # stopped after rung 1
    early_good = trial(TrialState.PRUNED, steps={1: 0.01})  # stopped after rung 0
    early_bad = trial(TrialState.PRUNED, steps={1: 0.9})
    order = [fitness(t) for t in (complete, late, early_good, early_bad)]
    assert order == sorted(order) and order[0] == 50.0
    assert fitness(late) == stopped_fitness(0.2, 4) == STOPPED_PENALTY / 4 + 0.2
    # no reported value (a trial pruned past the budget) or a failure: the worst
    assert fitness(trial(TrialState.PRUNED)) == math.inf
    assert fitness(trial(TrialState.FAIL)) == math.inf
    # a maximised study: the sign flips the score, the penalty stays a penalty
    assert fitness(late, sign=-1.0) == stopped_fitness(-0.2, 4)


def test_dbo_runs_a_scheduled_study_to_budget_and_keeps_a_completed_trial_best(tmp_path):
    from auvid.tuning.sampler import population_state

    study, _ = run_scheduled(tmp_path, sampler="dbo", n_trials=16, reduction=2)
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 16 and any(t.state == TrialState.PRUNED for t in trials)
    state = population_state(study)
    assert state["t"] >= 2  # the population moved on through phases whose beetles were stopped
    complete = [t.value for t in trials if t.state == TrialState.COMPLETE]
    # the global best DBO keeps is a completed trial's score, never a stopped one's
    assert state["best_f"] < STOPPED_PENALTY / 4 and state["best_f"] in complete


def test_schedule_columns_count_the_trials_per_rung_and_the_budget_in_final_trainings():
    rows = [{"rungs": [0.5]}, {"rungs": [0.4, 0.3]}, {"rungs": [0.2, 0.25, 0.1]}, {"rungs": []}]
    row, cumulative = st.schedule_columns(rows, [0.05, 0.25, 1.0])
    assert row["trials_rung0"] == 3 and row["trials_rung1"] == 2 and row["trials_rung2"] == 1
    assert row["best_rung0"] == 0.2 and row["best_rung1"] == 0.25 and row["best_rung2"] == 0.1
    assert cumulative == pytest.approx([0.05, 0.35, 1.65, 1.65]) and row["budget"] == 1.65
