"""The DTCN objective: a round's trials trained as stacks per replicate seed and scored on the
early-stopping tails (one-step RMSE or multi-step rollouts against persistence)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from synthetic import one_torch_thread, tiny_settings  # noqa: F401 (autouse fixture)

from auvid.tuning.objective import DTCNObjective, multi_step_scores
from auvid.tuning.runner import Task

HP = {"lr": 3e-3, "weight_decay": 1e-4, "neurons": 6, "keys": 3}


@pytest.fixture
def tiny(tiny_study):
    from auvid.models.training import FitSettings, prepare

    model, train = tiny_settings(["train.window_stride=8"])
    data = prepare(tiny_study / "data/denoised", model, train)
    fs = FitSettings.from_train(train, seed=0, epochs=1,
                                simulation=replace(train.simulation, mode="none"))
    return data, model, fs


def tasks_for(study_dir, specs):
    """Tasks of studies (one per DOF and seed) whose trials carry the given hyperparameters."""
    from test_runner import handles, settings

    t = settings(n_trials=4, samplers=["random"], dofs=("u", "r"),
                 storage=f"journal:{study_dir / 'tune.log'}")
    hs = {(h.dof, h.seed): h for h in handles(t, study_dir, seeds=(0, 1))}
    out = []
    for dof, seed, params in specs:
        h = hs[(dof, seed)]
        out.append(Task(h, h.study.ask(fixed_distributions=h.space), params))
    return out


def persistence_dtcns(data, model, dofs):
    """DTCNs whose output is a zero increment: the rollout holds the last value."""
    from auvid.models.dtcn import DTCN
    from auvid.models.training import model_config

    out = []
    for d in dofs:
        m = DTCN(model_config(model, len(data.inputs), HP)).eval()
        j = data.dof_index(d)
        with torch.no_grad():
            m.head.weight.zero_()
            m.head.bias.fill_(-float(data.scaler.y_mean[j] / data.scaler.y_std[j]))
        out.append(m)
    return out


def test_multi_step_score_is_one_for_persistence_and_scale_free(tiny):
    data, model, _ = tiny
    dofs = ["u", "v", "r"]
    scores = multi_step_scores(persistence_dtcns(data, model, dofs), dofs, data, 10, 10)
    np.testing.assert_allclose(scores, 1.0, atol=1e-5)
    from auvid.models.dtcn import DTCN
    from auvid.models.training import model_config

    torch.manual_seed(0)
    noisy = [DTCN(model_config(model, len(data.inputs), HP)).eval() for _ in dofs]
    s = multi_step_scores(noisy, dofs, data, 10, 10)
    assert s.shape == (3,) and np.all(np.isfinite(s)) and np.all(s != 1.0)


def test_free_run_score_rolls_each_early_stopping_tail_out_whole(tiny):
    data, model, _ = tiny
    seg, lengths = data.es_tails()
    assert len(seg) == len(lengths) == len(data.tables) == 7
    # each tail: the window before the cut, then every row to the test's end (NaN padded after)
    for i, frame in enumerate(data.tables.values()):
        assert lengths[i] == len(frame) - int(round(len(frame) * 0.85))
        assert np.isfinite(seg[i, :data.window + lengths[i]]).all()
        assert np.isnan(seg[i, data.window + lengths[i]:]).all()
    dofs = ["w", "q"]
    held = multi_step_scores(persistence_dtcns(data, model, dofs), dofs, data, None, 1)
    np.testing.assert_allclose(held, 1.0, atol=1e-5)  # the padding is left out, not NaN
    torch.manual_seed(1)
    from auvid.models.dtcn import DTCN
    from auvid.models.training import model_config

    other = [DTCN(model_config(model, len(data.inputs), HP)).eval() for _ in dofs]
    long, short = (multi_step_scores(other, dofs, data, h, 10) for h in (None, 10))
    assert np.all(np.isfinite(long)) and not np.allclose(long, short)


def test_objective_trains_each_seeds_trials_together_and_scores_them(study_dir, tiny):
    from auvid.models.training import ModelSpec, fit

    data, model, fs = tiny
    one_step = replace(_objective_settings(), kind="one_step")
    specs = [("u", 0, HP), ("r", 0, HP | {"neurons": 4}), ("u", 1, HP | {"lr": 1e-2}),
             ("r", 1, HP)]
    tasks = tasks_for(study_dir, specs)
    values = DTCNObjective(data, model, fs, one_step, stack=24)(tasks)
    # the trials of one replicate seed are one stack, trained with that seed in order of GRU size
    for seed in (0, 1):
        idx = sorted((i for i, (_, s, _) in enumerate(specs) if s == seed),
                     key=lambda i: (specs[i][2]["neurons"], i))
        ref = fit([ModelSpec(specs[i][0], specs[i][2], seed) for i in idx], data, model,
                  replace(fs, seed=seed))
        for i, r in zip(idx, ref, strict=True):
            assert values[i] == r.val_rmse
            assert tasks[i].trial.user_attrs["one_step_rmse"] == r.val_rmse
            assert tasks[i].trial.user_attrs["epochs"] == 1
    multi = DTCNObjective(data, model, fs, _objective_settings(), stack=24)(
        tasks_for(study_dir / "m", specs))
    ref = fit([ModelSpec("r", HP | {"neurons": 4}, 0), ModelSpec("u", HP, 0)], data, model, fs)
    expected = multi_step_scores([r.model for r in ref], ["r", "u"], data, 10, 10)
    np.testing.assert_allclose(multi[1::-1], expected, rtol=1e-6)
    assert all(0.0 < v < 10.0 for v in multi)


def test_a_diverged_trial_fails_alone_and_a_failed_stack_fails_all_its_trials(study_dir, tiny):
    data, model, fs = tiny
    specs = [("u", 0, HP), ("r", 0, HP | {"lr": 1e30}), ("u", 1, HP)]
    values = DTCNObjective(data, model, fs, _objective_settings(), stack=24)(
        tasks_for(study_dir, specs))
    assert isinstance(values[1], FloatingPointError) and "diverged" in str(values[1])
    assert isinstance(values[0], float) and isinstance(values[2], float)
    # a whole stack that cannot train: each of its trials gets the exception, the rest go on
    bad = replace(data, y_fit=np.full_like(data.y_fit, np.nan))
    values = DTCNObjective(bad, model, fs, _objective_settings(), stack=1)(
        tasks_for(study_dir / "b", [("u", 0, HP), ("r", 0, HP)]))
    assert all(type(v).__name__ == "TrainingDiverged" for v in values)


def _objective_settings():
    from auvid.tuning.settings import ObjectiveSettings

    return ObjectiveSettings(kind="multi_step", horizon=10, stride=10, holdout=())


def test_a_schedule_trains_each_rung_at_its_budget_and_completes_with_the_last(study_dir, tiny):
    import optuna

    from auvid.tuning.hpo import RUNG_VALUES

    data, model, fs = tiny
    rungs = [(data, fs), (data, replace(fs, epochs=2))]
    specs = [("u", 0, HP | {"lr": lr}) for lr in (1e-3, 3e-3, 1e-2, 2e-3)]
    tasks = tasks_for(study_dir, specs)
    objective = DTCNObjective(data, model, fs, _objective_settings(), stack=24, rungs=rungs,
                              reduction=2)
    values = objective(tasks)
    first = [v for v, _ in objective.score(specs, rung=0)]
    assert [t.trial.user_attrs[RUNG_VALUES][0] for t in tasks] == first
    on = [i for i, v in enumerate(values) if not isinstance(v, optuna.TrialPruned)]
    stopped = [i for i in range(4) if i not in on]
    assert on and stopped  # the first trial leads its rung and goes on; not every one does
    # the trials that went on trained afresh at 2 epochs: their value is that training's score
    second = [v for v, _ in objective.score([specs[i] for i in on], rung=1)]
    assert [values[i] for i in on] == second
    assert all(tasks[i].trial.user_attrs["epochs"] == 2 for i in on)
    assert all(tasks[i].trial.user_attrs["epochs"] == 1 for i in stopped)
    assert min(first[i] for i in on) == min(first)  # the best at rung 0 was promoted
    # score() without a rung trains at the last one (the untuned reference is scored there)
    assert [v for v, _ in objective.score([specs[i] for i in on])] == second
