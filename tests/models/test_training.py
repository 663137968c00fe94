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
