"""The agreed training API: prepare_dof_data / fit_dof, seeding, pruning, divergence."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import tiny_cfg

HP = {"lr": 3e-3, "weight_decay": 1e-4, "neurons": 6, "keys": 3}


def test_prepare_uses_training_tests_only_and_scales_on_fit_samples(tiny_study):
    from auvid.models.training import prepare_dof_data

    cfg = tiny_cfg(["train.window_stride=1"])
    data = prepare_dof_data(cfg, "r")
    assert data.x_fit.shape[1:] == (6, 10) and data.x_fit.dtype == np.float32
    assert len(data.fit_windows.k) == len(data.x_fit)
    assert set(np.unique(data.fit_windows.test)) == set(range(7))  # the 7 training tests
    assert abs(float(data.x_fit.reshape(-1, 10).mean(0)[5])) < 1e-4  # fit samples standardised
    assert data.dt == pytest.approx(0.04)
    assert data.envelope.names == list(cfg.model.inputs)


def test_fit_is_deterministic_and_reports_physical_rmse(tiny_study):
    from auvid.models.training import fit_dof, prepare_dof_data

    cfg = tiny_cfg(["train.window_stride=4"])
    data = prepare_dof_data(cfg, "q")
    a = fit_dof(cfg, "q", HP, data, max_epochs=2)
    b = fit_dof(cfg, "q", HP, data, max_epochs=2)
    assert a.val_rmse == b.val_rmse and np.isfinite(a.val_rmse)
    assert len(a.history) == 2 and a.val_rmse == pytest.approx(min(a.history), rel=1e-5)
    # physical units: the same order as the spread of the increments, not of the scaled target
    incr = np.diff(data.es_windows.nu_next[:, data.dof_index])
    assert a.val_rmse < 10 * np.std(incr) + 1e-9


def test_optuna_trial_gets_epoch_values(tiny_study):
    import optuna

    from auvid.models.training import fit_dof, prepare_dof_data

    cfg = tiny_cfg(["train.window_stride=8"])
    data = prepare_dof_data(cfg, "u")
    study = optuna.create_study(pruner=optuna.pruners.NopPruner())
    study.optimize(lambda t: fit_dof(cfg, "u", HP, data, trial=t, max_epochs=2).val_rmse,
                   n_trials=1)
    trial = study.trials[0]
    assert trial.state == optuna.trial.TrialState.COMPLETE
    assert sorted(trial.intermediate_values) == [0, 1]


def test_nan_training_raises_a_clear_error(tiny_study):
    from auvid.models.lightning import TrainingDiverged
    from auvid.models.training import fit_dof, prepare_dof_data

    cfg = tiny_cfg(["train.window_stride=8"])
    data = prepare_dof_data(cfg, "v")
    data.y_fit[:] = np.nan
    with pytest.raises(TrainingDiverged, match="NaN|nan"):
        fit_dof(cfg, "v", HP, data, max_epochs=1)


def test_bad_hyperparameters_and_dof(tiny_study):
    from auvid.models.features import SampleError
    from auvid.models.training import fit_dof, prepare_dof_data

    cfg = tiny_cfg()
    data = prepare_dof_data(cfg, "v")
    with pytest.raises(SampleError, match="miss"):
        fit_dof(cfg, "v", {"lr": 1e-3}, data)
    with pytest.raises(ValueError, match="prepared for 'v'"):
        fit_dof(cfg, "u", HP, data)
    with pytest.raises(SampleError, match="not modelled"):
        prepare_dof_data(tiny_cfg(["train.dofs=[u,v]"]), "r")


def test_rollout_feeds_back_its_own_predictions_and_the_data_for_the_rest():
    import torch

    from auvid.models.lightning import rollout

    W, H = 4, 5
    seg = torch.arange(2 * (W + H) * 3, dtype=torch.float32).reshape(2, W + H, 3)
    # a "model" that returns the last value of input column 0 (the modelled DOF) plus one
    step = lambda win: win[:, -1, 0] + 1.0  # noqa: E731
    out = rollout(step, seg, W, column=0, gain=1.0, offset=0.0, increment=False)
    expected = seg[:, W - 1, 0][:, None] + torch.arange(1, H + 1)  # own feedback, not the data
    assert torch.equal(out, expected)
    # increment target: own + gain * out + offset; the other columns come from the data
    other = lambda win: win[:, -1, 2]  # noqa: E731
    out = rollout(other, seg, W, column=0, gain=0.5, offset=1.0, increment=True)
    ref, own = [], seg[:, W - 1, 0]
    for h in range(H):
        own = own + 0.5 * seg[:, W - 1 + h, 2] + 1.0
        ref.append(own)
    assert torch.allclose(out, torch.stack(ref, dim=1))


def test_rollout_fine_tuning_lowers_the_multi_step_error(tiny_study):
    from auvid.models.training import fit_dof, prepare_dof_data

    ro = ["train.rollout.epochs=4", "train.rollout.horizon=10", "train.rollout.stride=10",
          "train.rollout.patience=4", "train.rollout.lr_factor=0.1"]
    cfg = tiny_cfg(["train.window_stride=4", *ro])
    data = prepare_dof_data(cfg, "r")
    assert data.seg_fit.shape[1:] == (data.window + 10, 10) and data.seg_fit.dtype == np.float32
    tuned = fit_dof(cfg, "r", HP, data, max_epochs=2)
    plain = fit_dof(cfg, "r", HP, data, max_epochs=2, rollout=False)
    assert plain.rollout_rmse is None and tuned.rollout_epochs >= 1
    assert len(tuned.rollout_history) == tuned.rollout_epochs
    # the rollout error of the one-step model, on the same early-stopping segments
    import torch

    from auvid.models.lightning import rollout

    col = data.inputs.index("r")
    xs = float(data.scaler.x_std[col])
    gain, offset = data.y_std / xs, float(data.scaler.y_mean[data.dof_index]) / xs
    with torch.no_grad():
        pred = rollout(plain.model, torch.as_tensor(data.seg_es), data.window, col, gain, offset,
                       True).numpy()
    before = float(np.sqrt(np.mean((pred - data.seg_es[:, data.window:, col]) ** 2)) * xs)
    assert tuned.rollout_kept and tuned.rollout_rmse < before
    with pytest.raises(Exception, match="rollout"):
        prepare_dof_data(tiny_cfg(["train.rollout.epochs=1", "train.rollout.horizon=0"]), "r")
