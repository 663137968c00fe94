"""The training API: ``prepare`` once for every DOF, ``fit`` a stack of models (seeds, divergence,
the simulation phase, ensemble mode)."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
import torch
from synthetic import tiny_settings

from auvid.models.features import SampleError
from auvid.models.settings import SettingsValueError
from auvid.models.training import (
    FitSettings,
    ModelSpec,
    fit,
    mirrored,
    one_step_rmse,
    prepare,
)

HP = {"lr": 3e-3, "weight_decay": 1e-4, "neurons": 6, "keys": 3}
DOFS = ["u", "v", "w", "p", "q", "r"]
INPUTS_6DOF = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]  # model.inputs: auto


@pytest.fixture
def tiny(tiny_study):
    """(data, model settings, fit settings) of the tiny dataset: every 4th window, 2 epochs."""
    model, train = tiny_settings(["train.window_stride=4"])
    data = prepare(tiny_study / "data/denoised", model, train)
    return data, model, FitSettings.from_train(train, seed=0)


def same_model(a, b) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(t, sb[n]) for n, t in sa.items())


def same_weights(a, b) -> bool:
    """Two fit results with the same weights."""
    return same_model(a.model, b.model)


def test_prepare_uses_training_tests_only_and_scales_on_fit_samples(tiny_study, tiny_tables):
    model, train = tiny_settings(["train.window_stride=1", "train.dofs=[r,u,q]"])
    data = prepare(tiny_study / "data/denoised", model, train)
    manifest, _ = tiny_tables
    assert data.dofs == ["r", "u", "q"]  # train.dofs order
    assert data.x_fit.shape[1:] == (6, 10) and data.x_fit.dtype == np.float32
    assert data.y_fit.shape == (len(data.x_fit), 3) and data.y_es.shape == (len(data.x_es), 3)
    assert sorted(data.tables) == sorted(manifest.names("train"))  # never the validation tests
    assert set(np.unique(data.fit_windows.test)) == set(range(7))
    flat = data.x_fit.reshape(-1, 10)
    np.testing.assert_allclose(flat.mean(0), 0.0, atol=1e-4)  # standardised on the fit samples
    np.testing.assert_allclose(data.y_fit.mean(0), 0.0, atol=1e-4)
    assert np.abs(data.x_es.reshape(-1, 10).mean(0)).max() > 1e-3  # ... not on the held-out ones
    assert data.dt == pytest.approx(0.04) and data.envelope.names == INPUTS_6DOF
    assert data.y_std("q") == pytest.approx(float(data.scaler.y_std[2]))
    # the early-stopping windows predict only the last 15 % of each test
    for i, name in enumerate(data.tables):
        n = len(data.tables[name])
        k_es = data.es_windows.k[data.es_windows.test == i]
        k_fit = data.fit_windows.k[data.fit_windows.test == i]
        cut = int(round(n * 0.85))
        assert k_es.min() + 1 >= cut - 1 and k_fit.max() + 1 < cut
    with pytest.raises(SampleError, match="not modelled"):
        data.dof_index("v")


def test_prepare_with_mirror_adds_the_mirror_images(tiny_study, tiny_tables):
    _, tables = tiny_tables
    frame = tables["hzz_20_20"]
    m = mirrored({"hzz_20_20": frame})["hzz_20_20~mirror"]
    for c in ("v", "p", "r", "y", "phi", "psi", "delta1"):
        np.testing.assert_array_equal(m[c], -frame[c])
    for c in ("u", "w", "q", "theta", "z", "delta2"):
        np.testing.assert_array_equal(m[c], frame[c])
    model, train = tiny_settings(["train.window_stride=1"])
    data = prepare(tiny_study / "data/denoised", model, train, mirror=True)
    assert len(data.tables) == 14 and data.mirror
    assert not prepare(tiny_study / "data/denoised", model, train).mirror
    # the sway and yaw of the mirrored set are symmetric: their fit means vanish
    j = data.dofs.index("v")
    assert abs(float(data.scaler.y_mean[j])) < 1e-9 * float(data.scaler.y_std[j])


def test_fit_same_seed_same_results_other_seed_differs(tiny):
    data, model, fs = tiny
    specs = [ModelSpec("u", HP, 0), ModelSpec("r", HP | {"neurons": 4}, 0)]
    a, b = fit(specs, data, model, fs), fit(specs, data, model, fs)
    for x, y in zip(a, b, strict=True):
        assert x.val_rmse == y.val_rmse and x.history == y.history and same_weights(x, y)
        assert np.isfinite(x.val_rmse) and not x.diverged
        assert x.epochs == 2 and len(x.history) == 2
        # the reported RMSE is the best epoch's, in physical units
        assert x.val_rmse == pytest.approx(np.sqrt(min(x.history)) * data.y_std(x.dof), rel=1e-6)
    other = fit([replace(s, seed=1) for s in specs], data, model, replace(fs, seed=1))
    for x, y in zip(a, other, strict=True):
        assert x.val_rmse != y.val_rmse and not same_weights(x, y)
    # the best early-stopping weights are what comes back: their one-step RMSE is val_rmse
    got = one_step_rmse([r.model for r in a], ["u", "r"], data)
    assert got["u"] == pytest.approx(a[0].val_rmse, rel=1e-4)
    assert got["r"] == pytest.approx(a[1].val_rmse, rel=1e-4)


def test_snapshots_are_the_models_shorter_trainings_keep(tiny):
    """A snapshot after e epochs of a longer run is the model an e-epoch training keeps, weight
    for weight; an epoch beyond the run's end gives the run's kept model; the kept model itself
    does not change by taking snapshots."""
    data, model, fs = tiny
    specs = [ModelSpec("u", HP, 0), ModelSpec("q", HP | {"neurons": 4, "lr": 1e-2}, 0)]
    long = replace(fs, epochs=4, patience=10)
    snap = fit(specs, data, model, replace(long, snapshots=(1, 3, 9)))
    plain = fit(specs, data, model, long)
    for e in (1, 3):
        short = fit(specs, data, model, replace(long, epochs=e))
        for s, r in zip(snap, short, strict=True):
            assert same_model(s.snapshots[e], r.model)
    for s, p in zip(snap, plain, strict=True):
        assert same_model(s.model, p.model) and s.val_rmse == p.val_rmse and not p.snapshots
        assert same_model(s.snapshots[9], s.model)  # beyond the run: its kept model
        assert not same_model(s.snapshots[1], s.model)  # training moved the weights


def test_a_diverging_member_drops_out_and_the_others_train_on(tiny):
    data, model, fs = tiny
    model = replace(model, dropout=0.0)  # no shared dropout stream: the others are unaffected
    good = [ModelSpec("u", HP, 0), ModelSpec("r", HP, 0)]
    bad = ModelSpec("v", HP | {"lr": 1e30}, 0)  # an absurd learning rate
    res = fit([good[0], bad, good[1]], data, model, fs)
    assert [r.diverged for r in res] == [False, True, False]
    assert res[1].val_rmse == np.inf
    alone = fit(good, data, model, fs)
    for r, a in zip([res[0], res[2]], alone, strict=True):
        assert np.isfinite(r.val_rmse)
        assert r.val_rmse == pytest.approx(a.val_rmse, rel=1e-5)


def test_every_member_diverging_is_a_clear_error(tiny):
    from auvid.models.lightning import TrainingDiverged

    data, model, fs = tiny
    data.y_fit[:] = np.nan
    with pytest.raises(TrainingDiverged, match="every model is NaN/inf at epoch 0"):
        fit([ModelSpec("v", HP, 0), ModelSpec("q", HP, 0)], data, model, fs)


def test_simulation_phase_keeps_a_members_weights_only_where_its_multi_step_loss_improved(tiny):
    data, model, fs = tiny
    sim = replace(fs.simulation, mode="dof", epochs=3, horizon=10, horizon_start=5, stride=10,
                  lr_factor=30.0, patience=3)
    # lr x 30 in the simulation phase: the slow member gains from it, the fast one overshoots
    specs = [ModelSpec("u", HP | {"lr": 1e-5}, 0), ModelSpec("r", HP | {"lr": 5e-2}, 0),
             ModelSpec("q", HP, 0)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # e.g. "modules in eval mode" while training
        warnings.filterwarnings("ignore", message=".*(treespec|LeafSpec).*")
        tuned = fit(specs, data, model, replace(fs, simulation=sim))
    plain = fit(specs, data, model, fs)  # the same one-step phase without simulation
    kept = [r.simulation_kept for r in tuned]
    assert True in kept and False in kept, kept  # both cases are exercised
    for t, p in zip(tuned, plain, strict=True):
        assert t.simulation_mode == "dof" and t.simulation_epochs == 3
        base, later = t.simulation_history[0], t.simulation_history[1:]
        assert len(later) == 3
        assert t.simulation_kept == (min(later) < base)
        assert same_weights(t, p) != t.simulation_kept  # not kept: the one-step weights exactly
        if not t.simulation_kept:
            assert t.val_rmse == pytest.approx(p.val_rmse, rel=1e-5)
    assert p.simulation_mode == "none" and p.simulation_history == []


def test_rollout_selection_keeps_the_epoch_whose_early_stopping_rollouts_are_best(tiny):
    from auvid.models.lightning import RolloutLoss
    from auvid.models.rollout import RolloutPlan
    from auvid.models.stack import StackedDTCN

    data, model, fs = tiny
    model = replace(model, dropout=0.0)
    select = replace(fs.select, kind="rollout", horizon=8, stride=10)
    specs = [ModelSpec("u", HP | {"lr": 2e-2}, 0), ModelSpec("r", HP | {"lr": 2e-2}, 0)]
    settings = replace(fs, epochs=5, patience=5, select=select)
    res = fit(specs, data, model, settings)
    plain = fit(specs, data, model, replace(settings, select=fs.select))
    _, seg_es = data.segments(8, 10)
    for r, p in zip(res, plain, strict=True):
        assert r.selection == "rollout" and p.selection == "one_step"
        assert len(r.history) == 5 and r.best_epoch == int(np.argmin(r.history))
        # the history is the early-stopping rollout loss; the kept weights are that epoch's
        net = StackedDTCN([r.model])
        plan = RolloutPlan.build("dof", [r.dof], data.inputs, data.dofs, data.scaler, data.target,
                                 data.dt, None)
        with torch.no_grad():
            got = RolloutLoss(plan, data.window, 8)(net, (torch.as_tensor(seg_es),), 0, False)
        assert float(got[0]) == pytest.approx(min(r.history), rel=1e-4)
        # the same one-step training: the two selections differ only in which epoch they keep
        assert r.history != p.history
        assert (r.best_epoch == p.best_epoch) == same_weights(r, p)
    # here u's rollouts prefer another epoch than its one-step loss does, r's the same one
    assert res[0].best_epoch != plain[0].best_epoch and res[1].best_epoch == plain[1].best_epoch
    # val_rmse stays the one-step early-stopping RMSE of the kept weights
    got = one_step_rmse([r.model for r in res], ["u", "r"], data)
    assert got["u"] == pytest.approx(res[0].val_rmse, rel=1e-4)
    assert got["r"] == pytest.approx(res[1].val_rmse, rel=1e-4)
    # one epoch has nothing to choose: one-step validation
    one = fit(specs[:1], data, model, replace(settings, epochs=1))
    assert one[0].selection == "one_step"


def test_ensemble_simulation_needs_whole_ensembles_in_dof_order(tiny):
    data, model, fs = tiny
    sim = replace(fs.simulation, mode="ensemble", epochs=1, horizon=5, horizon_start=5,
                  stride=20, patience=1)
    settings = replace(fs, simulation=sim, epochs=1)
    # refused before any training: on NaN targets training would fail differently
    nan = replace(data, y_fit=np.full_like(data.y_fit, np.nan))
    for dofs in (DOFS[:5], DOFS[::-1], DOFS + DOFS[:3]):
        with pytest.raises(SampleError, match="whole ensembles in DOF order"):
            fit([ModelSpec(d, HP, 0) for d in dofs], nan, model, settings)
    res = fit([ModelSpec(d, HP, 0) for d in DOFS], data, model, settings)
    assert [r.simulation_mode for r in res] == ["ensemble"] * 6
    assert all(np.isfinite(r.val_rmse) and len(r.simulation_history) == 2 for r in res)


def test_bad_hyperparameters_and_dofs_are_named(tiny_study, tiny):
    data, model, fs = tiny
    with pytest.raises(SettingsValueError, match=r"DOF v: hyperparameters .* miss \['weight_decay'"):
        fit([ModelSpec("v", {"lr": 1e-3, "neurons": 4, "keys": 2}, 0)], data, model, fs)
    with pytest.raises(SettingsValueError, match="impossible"):
        fit([ModelSpec("v", HP | {"lr": -1.0}, 0)], data, model, fs)
    with pytest.raises(SampleError, match="'x' is not modelled"):
        fit([ModelSpec("x", HP, 0)], data, model, fs)
    assert fit([], data, model, fs) == []
    m, t = tiny_settings(["train.dofs=[u,v]"])
    with pytest.raises(SampleError, match="not modelled"):
        prepare(tiny_study / "data/denoised", m, t).dof_index("r")


def test_rollout_segments_are_cut_like_the_windows(tiny):
    data, _, _ = tiny
    fit_seg, es_seg = data.segments(10, 5)
    assert fit_seg.shape[1:] == es_seg.shape[1:] == (data.window + 10, 10)
    assert fit_seg.dtype == np.float32
    assert data.segments(10, 5)[0] is fit_seg  # cached
    with pytest.raises(SampleError, match="too short"):
        data.segments(10_000, 5)
