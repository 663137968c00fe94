"""The free-running plant: constant trajectories when nothing changes, batching, envelope, files."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from auvid.data.schema import STATE
from auvid.models.baselines import DTCNPredictor, Persistence
from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.ensemble import EnsemblePlant, load_ensemble
from auvid.models.features import Envelope, Scaler
from auvid.vehicle.plant import Plant, PlantDiverged

INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]
DOFS = list(STATE[:6])


def envelope(margin=0.25):
    lo = np.array([-1, -1, -1, -1, -1, -1, -0.5, -0.5, -0.35, -0.35])
    return Envelope.fit(np.stack([lo, -lo])[:, None], INPUTS, margin)


def zero_change_dtcn_predictor(window=5):
    models = []
    for _ in DOFS:
        m = DTCN(DTCNConfig(len(INPUTS), window, filters=8, neurons=4, keys=2)).eval()
        with torch.no_grad():
            m.head.weight.zero_()
            m.head.bias.zero_()
        models.append(m)
    scaler = Scaler(np.zeros(len(INPUTS)), np.ones(len(INPUTS)), np.zeros(6), np.ones(6))
    return DTCNPredictor("dtcn", models, DOFS, scaler, "increment")


@pytest.mark.parametrize("predictor", ["persistence", "dtcn"])
def test_constant_state_when_the_model_predicts_no_change(predictor):
    pred = Persistence(DOFS) if predictor == "persistence" else zero_change_dtcn_predictor()
    plant = EnsemblePlant(pred, INPUTS, 5, 0.04, envelope(), DOFS)
    assert isinstance(plant, Plant)
    state = np.zeros(12)
    state[6:9] = [3.0, -2.0, 5.0]
    state[9:] = [0.02, -0.05, 1.0]
    plant.reset(state, np.array([0.1, -0.1]))
    for _ in range(50):
        out = plant.step(np.array([0.1, -0.1]))
    np.testing.assert_allclose(out, state, atol=1e-12)


def test_steady_surge_advances_along_the_heading():
    plant = EnsemblePlant(Persistence(DOFS), INPUTS, 5, 0.04, envelope(), DOFS)
    state = np.zeros(12)
    state[0], state[11] = 0.5, np.pi / 2  # 0.5 m/s heading east
    plant.reset(state)
    for _ in range(100):
        out = plant.step(np.zeros(2))
    np.testing.assert_allclose(out[6:9], [0.0, 0.5 * 4.0, 0.0], atol=1e-9)
    plant.current_ned = np.array([0.1, 0.0, 0.0])
    before = plant.state
    after = plant.step(np.zeros(2))
    np.testing.assert_allclose(after[6] - before[6], 0.1 * 0.04, atol=1e-12)


def test_batched_steps_equal_single_steps():
    pred = zero_change_dtcn_predictor()
    with torch.no_grad():
        for m in pred.models:
            m.head.bias.fill_(0.01)
    pred = DTCNPredictor("dtcn", pred.models, DOFS, pred.scaler, "increment")
    rng = np.random.default_rng(0)
    states = rng.normal(scale=0.05, size=(3, 12))
    rud = rng.normal(scale=0.05, size=(3, 2))
    batched = EnsemblePlant(pred, INPUTS, 5, 0.04, envelope(), DOFS)
    batched.reset(states, rud)
    single = [EnsemblePlant(pred, INPUTS, 5, 0.04, envelope(), DOFS) for _ in range(3)]
    for b, p in enumerate(single):
        p.reset(states[b], rud[b])
    for _ in range(5):
        out = batched.step(rud)
        for b, p in enumerate(single):
            np.testing.assert_allclose(out[b], p.step(rud[b]), atol=1e-6)


def test_leaving_the_envelope_raises_with_the_input_named():
    pred = zero_change_dtcn_predictor()
    with torch.no_grad():
        pred.models[1].head.bias.fill_(0.2)  # sway keeps accelerating
    pred = DTCNPredictor("dtcn", pred.models, DOFS, pred.scaler, "increment")
    plant = EnsemblePlant(pred, INPUTS, 5, 0.04, envelope(), DOFS)
    plant.reset(np.zeros(12))
    with pytest.raises(PlantDiverged, match=r"v = .* outside"):
        for _ in range(100):
            plant.step(np.zeros(2))


def test_nan_state_raises():
    plant = EnsemblePlant(Persistence(DOFS), INPUTS, 5, 0.04, envelope(), DOFS)
    bad = np.zeros(12)
    bad[3] = np.nan
    with pytest.raises(PlantDiverged, match="NaN"):
        plant.reset(bad)


def test_rudders_beyond_the_trained_range_are_saturated():
    plant = EnsemblePlant(Persistence(DOFS), INPUTS, 3, 0.04, envelope(), DOFS)
    plant.reset(np.zeros(12))
    plant.step(np.array([1.0, -1.0]))
    np.testing.assert_allclose(plant._past[0, -1, -2:], [0.35, -0.35])


def test_missing_models_name_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match=str(tmp_path / "manifest.json")):
        load_ensemble(tmp_path, "dtcn")
