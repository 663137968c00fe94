"""The grey box (issue 30): a least-squares manoeuvring backbone plus DTCN residuals trained for
simulation. The torch backbone of the rollouts equals the numpy one; the residual is gated to zero
outside the training data and bounded; the fitted hybrid sails the held-out manoeuvres free; the
backbone's six-DOF terms and the term filter for fewer DOFs; the refinement of the backbone by
simulation error."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
import torch
from synthetic import tiny_settings

from auvid.data.schema import STATE, write_dataset
from auvid.evaluation import freerun
from auvid.models.ensemble import EnsemblePlant
from auvid.models.features import Envelope
from auvid.models.hybrid import (
    HybridPredictor,
    Tails,
    TorchBackbone,
    backbone_next,
    fit_hybrid,
    gate,
    refine_backbone,
    residual_data,
    select_residuals,
)
from auvid.models.maneuvering import ManeuveringError, fit_maneuvering, usable_terms
from auvid.models.settings import RefineSettings
from auvid.models.training import FitSettings, prepare

LENGTH, GRAVITY = 1.33, 9.81


@pytest.fixture(scope="module")
def settings(repo_root):
    cwd = os.getcwd()
    os.chdir(repo_root)
    try:
        return tiny_settings(["train.hybrid.epochs=2", "train.hybrid.horizons=[0,8]",
                              "train.hybrid.simulation_epochs=1"])
    finally:
        os.chdir(cwd)


@pytest.fixture(scope="module")
def data(tiny_tables, tmp_path_factory, settings):
    manifest, tables = tiny_tables
    folder = tmp_path_factory.mktemp("hybrid") / "denoised"
    write_dataset(folder, manifest, tables)
    model, train = settings
    return prepare(folder, model, train)


@pytest.fixture(scope="module")
def backbone(data, settings):
    _, train = settings
    return fit_maneuvering(list(data.tables.values()), data.dofs, train.hybrid.backbone, LENGTH,
                           GRAVITY, data.dt, data.inputs)


@pytest.fixture(scope="module")
def fitted(data, backbone, settings):
    model, train = settings
    return fit_hybrid(data, backbone, model, FitSettings.from_train(train, 0), train.hybrid, 0)


def test_the_backbone_models_all_six_dofs_with_its_own_terms(backbone, data):
    assert backbone.dofs == ["u", "v", "w", "p", "q", "r"]
    assert "ds" in backbone.terms["q"] and backbone.uses_ds
    w = data.es_windows
    nxt = backbone_next(backbone, w.x, w.state, w.rudders, data.dofs)
    err = np.sqrt(np.mean((nxt - w.nu_next) ** 2, axis=0))
    hold = np.sqrt(np.mean((w.nu_now - w.nu_next) ** 2, axis=0))
    assert np.all(err < hold), (err, hold)  # one step ahead, better than holding the state


def test_the_torch_backbone_equals_the_numpy_one(backbone, data):
    res, _ = residual_data(data, backbone)
    tb = TorchBackbone(backbone, res.dofs, res.inputs, res.scaler)
    w = data.es_windows
    x = torch.as_tensor(res.scaler.x(w.x[:50, -1:]))[:, 0]  # (B, F) last rows, scaled
    got = tb(x[:, None].expand(-1, len(res.dofs), -1)).numpy()  # (B, M): model m's own DOF
    step = backbone_next(backbone, w.x[:50], w.state[:50], w.rudders[:50], res.dofs) - w.nu_now[:50]
    np.testing.assert_allclose(got * res.scaler.y_std, step, rtol=2e-3, atol=1e-6)


def test_the_residual_is_the_target_minus_the_backbone(backbone, data):
    res, largest = residual_data(data, backbone)
    y = res.y_fit * res.scaler.y_std + res.scaler.y_mean
    w = data.fit_windows
    step = backbone_next(backbone, w.x, w.state, w.rudders, data.dofs) - w.nu_now
    np.testing.assert_allclose(y + step, w.increment if w.increment is not None
                               else w.nu_next - w.nu_now, atol=1e-6)
    np.testing.assert_allclose(largest, np.abs(y).max(axis=0), rtol=1e-5)
    assert res.inputs == data.inputs and np.array_equal(res.x_fit, data.x_fit)


def test_the_gate_shrinks_the_residual_to_zero_beyond_the_training_data():
    env = Envelope.fit(np.array([[[0.0, -1.0]], [[1.0, 1.0]]]), ["a", "b"], 0.5)
    last = np.array([[0.5, 0.0],     # inside: 1
                     [1.25, 0.0],    # half-way to the envelope's edge (1.5): 0.5
                     [1.5, 0.0],     # at the edge: 0
                     [0.5, -3.0]])   # beyond it on the other input: 0
    np.testing.assert_allclose(gate(env, last), [1.0, 0.5, 0.0, 0.0])


class _Const:
    """A residual that always says ``value``."""

    def __init__(self, value):
        self.value = np.asarray(value, float)

    def predict(self, x, state, rudders):
        return np.broadcast_to(self.value, (len(x), len(self.value))).copy()


def test_a_dof_left_to_the_backbone_gets_no_residual(backbone, data):
    D = len(data.dofs)
    w = data.es_windows
    active = np.array([d != "u" for d in data.dofs])
    hy = HybridPredictor(backbone, _Const(np.full(D, 1e-4)), data.envelope, np.ones(D),
                         data.dofs, active)
    base = backbone_next(backbone, w.x[:3], w.state[:3], w.rudders[:3], data.dofs)
    np.testing.assert_allclose(hy.predict(w.x[:3], w.state[:3], w.rudders[:3]),
                               base + 1e-4 * active)


def test_the_prediction_is_backbone_plus_the_bounded_gated_residual(backbone, data):
    D = len(data.dofs)
    bound = np.full(D, 1e-3)
    w = data.es_windows
    far = w.x[:4].copy()
    far[:, -1, data.inputs.index("u")] = data.envelope.high[data.inputs.index("u")]  # edge
    base = backbone_next(backbone, w.x[:4], w.state[:4], w.rudders[:4], data.dofs)
    hy = HybridPredictor(backbone, _Const(np.full(D, 5.0)), data.envelope, bound, data.dofs)
    np.testing.assert_allclose(hy.predict(w.x[:4], w.state[:4], w.rudders[:4]), base + bound)
    base_far = backbone_next(backbone, far, w.state[:4], w.rudders[:4], data.dofs)
    np.testing.assert_allclose(hy.predict(far, w.state[:4], w.rudders[:4]), base_far)


def test_the_hybrid_chooses_a_truncation_and_sails_the_validation_tests(fitted, data,
                                                                         tiny_tables):
    assert set(fitted.tail_scores) == {0, 8}
    assert fitted.horizon == min(fitted.tail_scores, key=lambda h: (fitted.tail_scores[h], h))
    assert all(np.isfinite(v) for v in fitted.tail_scores.values())
    assert [r.dof for r in fitted.results] == data.dofs
    assert set(fitted.dropped) <= set(data.dofs)  # residuals that did not help the tails: off
    assert [not a for a in fitted.predictor.active] == [d in fitted.dropped for d in data.dofs]
    manifest, tables = tiny_tables
    names = manifest.names("validation")
    plant = EnsemblePlant(fitted.predictor, data.inputs, data.window, data.dt, data.envelope,
                          data.dofs, "hybrid", saturate_rudders=False)
    arrays = [freerun.test_arrays(tables[n]) for n in names]
    run = freerun.free_run(plant, [a[0] for a in arrays], [a[1] for a in arrays])
    assert run.stop_reason == [""] * len(names), run.stop_reason
    for (states, _), sim in zip(arrays, run.trajectories, strict=True):
        turning = np.std(states[:, STATE.index("r")]) > np.std(states[:, STATE.index("q")])
        for d in ("r", "v") if turning else ("q", "w"):  # the manoeuvre's own plane
            j = STATE.index(d)
            y, y_hat = states[data.window:, j], sim[data.window:, j]
            hold = np.sqrt(np.mean((y - y[0]) ** 2))
            assert np.sqrt(np.mean((y - y_hat) ** 2)) < hold, d


def test_backbone_terms_of_absent_dofs_are_left_out_and_named(settings):
    _, train = settings
    kept, dropped = usable_terms(train.hybrid.backbone.terms, ["u", "v", "r"])
    assert set(kept) == {"u", "v", "r"}
    assert "u: w*w" in dropped and "v: p" in dropped and "v: gl*phi" in dropped
    assert all("ds" not in t and "w" not in t.split("*") for t in kept["u"])
    bad = dataclasses.replace(train.hybrid.backbone, terms={"u": ["w*w"], "v": ["v"], "r": ["r"]})
    with pytest.raises(ManeuveringError, match=r"term 'w\*w' needs heave"):
        fit_maneuvering([], ["u", "v", "r"], bad, LENGTH, GRAVITY, 0.04)


def test_the_plant_sails_logged_rudders_unless_told_to_saturate(fitted, data):
    w = data.es_windows
    beyond = np.array([data.envelope.hi_data[data.inputs.index("delta1")] + 0.1, 0.0])
    for saturate, given in ((True, beyond[0] - 0.1), (False, beyond[0])):
        seen = []

        class Spy:
            dofs = data.dofs

            def predict(self, x, state, rudders, _seen=seen):
                _seen.append(rudders[0, 0])
                return state[:, [STATE.index(d) for d in data.dofs]]

        plant = EnsemblePlant(Spy(), data.inputs, data.window, data.dt, data.envelope,
                              data.dofs, "spy", saturate_rudders=saturate)
        plant.reset(w.state[0], w.rudders[0])
        plant.step(beyond)
        assert seen[-1] == pytest.approx(given)
        assert np.degrees(plant.rudder_excess[0, 0]) == pytest.approx(np.degrees(0.1))


def test_a_three_dof_ship_gets_a_hybrid_of_its_dofs_that_sails_the_validation_tests(
        tiny_tables, tmp_path, settings):
    """Surge, sway and yaw only (a ship's log without roll): the backbone keeps the terms of
    those DOFs, the hybrid has one residual per DOF, and it sails the held-out turns free."""
    import copy

    manifest, tables = copy.deepcopy(tiny_tables)
    manifest.dofs = ["u", "v", "r"]
    three = {n: f.drop(columns=["w", "q", "p"]) for n, f in tables.items()}
    write_dataset(tmp_path / "three", manifest, three)
    model, train = settings
    data = prepare(tmp_path / "three", model, train)
    assert data.dofs == ["u", "v", "r"] and data.inputs == ["u", "v", "r", "delta1"]
    kept, _ = usable_terms(train.hybrid.backbone.terms, data.dofs)
    backbone = fit_maneuvering(list(data.tables.values()), data.dofs,
                               dataclasses.replace(train.hybrid.backbone, terms=kept), LENGTH,
                               GRAVITY, data.dt, data.inputs)
    fitted = fit_hybrid(data, backbone, model, FitSettings.from_train(train, 0), train.hybrid, 0)
    assert [r.dof for r in fitted.results] == ["u", "v", "r"]
    plant = EnsemblePlant(fitted.predictor, data.inputs, data.window, data.dt, data.envelope,
                          data.dofs, "hybrid", saturate_rudders=False)
    names = manifest.names("validation")
    arrays = [freerun.test_arrays(three[n]) for n in names]
    run = freerun.free_run(plant, [a[0] for a in arrays], [a[1] for a in arrays])
    assert run.stop_reason == [""] * len(names), run.stop_reason
    for (states, _), sim in zip(arrays, run.trajectories, strict=True):
        if np.std(states[:, STATE.index("r")]) < 1e-3:  # a vertical manoeuvre: nothing to sail
            continue
        for d in ("v", "r"):
            j = STATE.index(d)
            y, y_hat = states[data.window:, j], sim[data.window:, j]
            assert np.sqrt(np.mean((y - y_hat) ** 2)) < np.sqrt(np.mean((y - y[0]) ** 2)), d


def _tails_error(data, backbone) -> np.ndarray:
    res, _ = residual_data(data, backbone)
    return Tails(res, TorchBackbone(backbone, res.dofs, res.inputs, res.scaler)).per_dof()


def test_no_refinement_steps_keep_the_least_squares_backbone(data, backbone):
    out = refine_backbone(data, backbone, RefineSettings(0, 8, 0.01), 10)
    assert out.backbone is backbone and out.step == 0
    assert out.relative_error == {d: 1.0 for d in data.dofs}


def test_the_refinement_repairs_a_biased_backbone_on_the_tails(data, backbone):
    """Every coefficient half its least-squares value: the steps on the fit segments' free runs
    lower the error of the held-out tails (reported as measured), and move the coefficients
    back towards the least-squares ones (the noise-free tests' own)."""
    biased = dataclasses.replace(backbone, coefficients={
        d: 0.5 * c for d, c in backbone.coefficients.items()})
    out = refine_backbone(data, biased, RefineSettings(40, 25, 0.003), 10)
    assert out.step in (10, 20, 30, 40)
    rel = np.array([out.relative_error[d] for d in data.dofs])
    assert rel.mean() < 0.8, rel
    measured = _tails_error(data, out.backbone) / _tails_error(data, biased)
    np.testing.assert_allclose(measured, rel, rtol=1e-4)

    def distance(model):
        return sum(np.sum(np.abs(model.coefficients[d] - c) / (np.abs(c) + 1e-3 * np.abs(c).max()))
                   for d, c in backbone.coefficients.items())

    assert distance(out.backbone) < distance(biased)


def test_a_residual_switched_off_on_the_tails_adds_nothing(data, backbone):
    """The tails' runs with every DOF's network switched off are the backbone's alone: the
    networks' output stands in for a zero residual in their scaled units, not for the fit
    samples' mean residual (the scaled zero)."""
    res, _ = residual_data(data, backbone)
    assert np.any(np.abs(res.scaler.y_mean) > 0)  # a scaled zero is not a zero residual
    tails = Tails(res, TorchBackbone(backbone, res.dofs, res.inputs, res.scaler))

    class Busy(torch.nn.Module):  # any network: its output must not count where switched off
        def forward(self, x):
            return torch.ones(x.shape[0], x.shape[1])

    D = len(res.dofs)
    alone = tails.per_dof()
    np.testing.assert_allclose(tails.per_dof(Busy(), np.zeros(D, bool)), alone, rtol=1e-6)
    assert not np.allclose(tails.per_dof(Busy(), np.ones(D, bool)), alone, rtol=1e-3)
    one = np.eye(D, dtype=bool)[0]  # only u's network on: the other DOFs feel it through u only
    assert tails.per_dof(Busy(), one)[0] != alone[0]


def test_per_test_errors_pool_to_the_per_dof_error(data, backbone):
    """Each training test's tail has its own row, and the rows pooled by samples are the
    per-DOF error."""
    res, _ = residual_data(data, backbone)
    tails = Tails(res, TorchBackbone(backbone, res.dofs, res.inputs, res.scaler))
    per_test = tails.per_test()
    assert per_test.shape == (len(res.tables), len(res.dofs))
    samples = tails.valid[:, 0, :].sum(dim=1).numpy()  # the rows each tail predicts
    np.testing.assert_array_equal(tails.samples, samples)
    np.testing.assert_allclose((per_test * samples[:, None]).sum(0) / samples.sum(),
                               tails.per_dof(), rtol=1e-9)


def _effects(table):
    """A relative-error function from each residual's (T, D) factor on the errors (products)."""
    table = np.asarray(table, float)

    def relative_error(active):
        return np.prod(np.where(np.asarray(active)[:, None, None], table, 1.0), axis=0)
    return relative_error


def test_a_residual_that_helps_only_the_long_test_is_not_kept():
    """DOF 0's residual halves its error on one test but triples it on two others: on samples
    pooled it might pay if that test is long, over tests it does not; DOF 1's helps every test."""
    table = np.ones((2, 3, 2))
    table[0, :, 0] = [0.5, 3.0, 3.0]
    table[1, :, 1] = [0.6, 0.7, 0.8]
    np.testing.assert_array_equal(select_residuals(_effects(table), 2), [False, True])


def test_a_residual_that_lowers_its_own_error_goes_if_it_raises_the_others():
    """DOF 0's residual lowers its own error but triples DOF 1's: the mean over tests and DOFs
    rises, so it goes; DOF 1's makes a tail diverge and goes; DOF 2's helps and stays."""
    table = np.ones((3, 2, 3))
    table[0, :, 0] = [0.8, 0.8]
    table[0, :, 1] = [3.0, 3.0]
    table[1, 0, 1] = np.inf
    table[2, :, 2] = [0.5, 0.5]
    np.testing.assert_array_equal(select_residuals(_effects(table), 3), [False, False, True])
