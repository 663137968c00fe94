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


def test_rudder_saturation_is_recorded_per_row_and_kept_rows_follow():
    plant = EnsemblePlant(Persistence(DOFS), INPUTS, 3, 0.04, envelope(), DOFS)
    plant.reset(np.zeros((3, 12)), np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.0]]))
    np.testing.assert_allclose(plant.rudder_excess, [[0, 0], [0.15, 0], [0, 0]], atol=1e-12)
    plant.step(np.array([[0.1, -1.0], [0.2, 0.0], [0.0, 0.0]]))
    plant.step(np.array([[0.1, -0.5], [0.2, 0.0], [-0.45, 0.0]]))
    # the largest excess beyond the trained range so far, per row and rudder
    np.testing.assert_allclose(plant.rudder_excess, [[0, 0.65], [0.15, 0], [0.10, 0]], atol=1e-12)
    plant.keep([0, 2])
    np.testing.assert_allclose(plant.rudder_excess, [[0, 0.65], [0.10, 0]], atol=1e-12)
    assert plant.step(np.zeros((2, 2))).shape == (2, 12)
    plant.reset(np.zeros(12))  # a new run starts from no excess
    assert plant.rudder_excess.shape == (1, 2) and not plant.rudder_excess.any()


def _models_dir(root, data):
    """A models/ folder with the DTCNs of two seeds (different weights), written by the store."""
    from auvid.models import store
    from auvid.models.training import FitResult, ModelSpec

    seeds = [3, 7]
    for seed in seeds:
        torch.manual_seed(seed)
        for d in data.dofs:
            model = DTCN(DTCNConfig(len(data.inputs), data.window, filters=8, neurons=4,
                                    keys=2)).eval()
            result = FitResult(spec=ModelSpec(d, {"lr": 1e-3, "weight_decay": 0.0, "neurons": 4,
                                                  "keys": 2}, seed), model=model, val_rmse=0.1,
                               epochs=1, best_epoch=0, history=[0.1], wall_s=0.0,
                               windows_per_s=1.0)
            store.save_dtcn(root / "dtcn" / f"s{seed}" / d, result, data, "dtcn", "hash")
    methods = {"dtcn": {"kind": "dtcn", "seeds": seeds, "data": "plain"},
               "persistence": {"kind": "persistence", "seeds": None, "data": "plain"}}
    store.write_manifest(root, data, methods, "hash", seeds=seeds, datasets={
        "plain": {"scaler": data.scaler.to_dict(), "envelope": data.envelope.to_dict()}})
    return seeds


def test_load_predictor_and_ensemble_by_seed(tiny_study, tmp_path):
    from synthetic import tiny_settings

    from auvid.models.ensemble import load_dtcn, load_predictor
    from auvid.models.training import prepare

    model, train = tiny_settings()
    data = prepare(tiny_study / "data/denoised", model, train)
    root = tmp_path / "models"
    seeds = _models_dir(root, data)
    first, meta = load_predictor(root, "dtcn")  # default: the first seed
    second, _ = load_predictor(root, "dtcn", seed=7)
    assert meta["seeds"] == seeds and first.dofs == data.dofs
    for d, m1, m2 in zip(data.dofs, first.models, second.models, strict=True):
        w3 = load_dtcn(root / "dtcn" / "s3" / d)[0].state_dict()
        w7 = load_dtcn(root / "dtcn" / "s7" / d)[0].state_dict()
        assert all(torch.equal(t, w3[n]) for n, t in m1.state_dict().items())
        assert all(torch.equal(t, w7[n]) for n, t in m2.state_dict().items())
        assert not torch.equal(w3["head.weight"], w7["head.weight"])
    assert isinstance(load_predictor(root, "persistence", seed=7)[0], Persistence)
    with pytest.raises(FileNotFoundError, match=r"no models for seed 5 \(trained seeds: \[3, 7\]\)"):
        load_predictor(root, "dtcn", seed=5)
    with pytest.raises(FileNotFoundError, match="dbo-dtcn.*run `auvid tune`"):
        load_predictor(root, "dbo-dtcn")
    with pytest.raises(ValueError, match="unknown method 'lstm'"):
        load_predictor(root, "lstm")
    plant = load_ensemble(root, "dtcn", seed=7)
    assert plant.window == data.window and plant.dt == pytest.approx(data.dt)
    state = np.zeros((2, 12))
    state[:, 0] = 1.5
    plant.reset(state)
    assert plant.step(np.zeros((2, 2))).shape == (2, 12)
    with pytest.raises(ValueError, match="dt=0.1 but the models"):
        load_ensemble(root, "dtcn", dt=0.1)
    (root / "dtcn" / "s7" / "q" / "weights.pt").unlink()
    with pytest.raises(FileNotFoundError, match=r"s7/q/weights.pt not found"):
        load_ensemble(root, "dtcn", seed=7)



def test_the_plant_loads_and_steps_with_mlflow_unavailable(tiny_study, tmp_path):
    import subprocess
    import sys

    from synthetic import tiny_settings

    from auvid.models.training import prepare

    model, train = tiny_settings()
    _models_dir(tmp_path / "models", prepare(tiny_study / "data/denoised", model, train))
    code = ("import sys, numpy as np; sys.modules['mlflow'] = None  # import mlflow fails\n"
            "from auvid.models.ensemble import load_ensemble\n"
            f"p = load_ensemble({str(tmp_path / 'models')!r}, 'dtcn', seed=3)\n"
            "s = np.zeros(12); s[0] = 1.5; p.reset(s); print(p.step(np.zeros(2)).shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(12,)"


def test_grouped_plant_drops_rows_and_the_rest_step_as_before(tiny_study, tmp_path):
    """Rows of two ensembles with one current each: after ``keep`` the remaining rows step as the
    same rows of the full batch do (their ensemble and their current follow them)."""
    from synthetic import tiny_settings

    from auvid.models.ensemble import load_ensembles
    from auvid.models.training import prepare

    model, train = tiny_settings()
    data = prepare(tiny_study / "data/denoised", model, train)
    root = tmp_path / "models"
    _models_dir(root, data)

    def plant_of():
        plant = load_ensembles(root, [("dtcn", 3), ("dtcn", 7)])
        plant.predictor.set_groups([0, 0, 1, 1])
        plant.current_ned = np.array([[0.0, 0, 0], [0.2, 0, 0], [0.0, 0.3, 0], [0.1, 0.1, 0]])
        state = np.zeros((4, 12))
        state[:, 0] = 1.5
        plant.reset(state)
        return plant

    full, part = plant_of(), plant_of()
    rud = np.full((4, 2), 0.05)
    for _ in range(3):
        full.step(rud)
        part.step(rud)
    part.keep([1, 2])
    for _ in range(3):
        a = full.step(rud)
        b = part.step(rud[[1, 2]])
    np.testing.assert_allclose(b, a[[1, 2]], rtol=1e-6, atol=1e-9)
    assert not np.allclose(a[1], a[2])  # the two rows differ: ensemble and current followed them


def test_grouped_plant_of_two_methods_steps_each_ensemble_as_alone(tiny_study, tmp_path):
    """Ensembles of two methods with different GRU sizes stack per method; every row steps as its
    own ensemble stepped alone (same rows, same currents)."""
    from synthetic import tiny_settings

    from auvid.models import store
    from auvid.models.ensemble import (
        GroupedDTCNPredictor,
        load_ensemble,
        load_ensembles,
        load_predictor,
    )
    from auvid.models.training import FitResult, ModelSpec, prepare

    model, train = tiny_settings()
    data = prepare(tiny_study / "data/denoised", model, train)
    root = tmp_path / "models"
    seeds = _models_dir(root, data)
    torch.manual_seed(11)
    for d in data.dofs:  # a second method with larger GRUs (a stack pads to its largest)
        net = DTCN(DTCNConfig(len(data.inputs), data.window, filters=8, neurons=7, keys=3)).eval()
        hp = {"lr": 1e-3, "weight_decay": 0.0, "neurons": 7, "keys": 3}
        store.save_dtcn(root / "dbo-dtcn" / "s3" / d,
                        FitResult(spec=ModelSpec(d, hp, 3), model=net, val_rmse=0.1, epochs=1,
                                  best_epoch=0, history=[0.1], wall_s=0.0, windows_per_s=1.0),
                        data, "dbo-dtcn", "hash")
    store.write_manifest(root, data, {"dtcn": {"kind": "dtcn", "seeds": seeds, "data": "plain"},
                                      "dbo-dtcn": {"kind": "dtcn", "seeds": [3], "data": "plain"}},
                         "hash", seeds=seeds, datasets={
                             "plain": {"scaler": data.scaler.to_dict(),
                                       "envelope": data.envelope.to_dict()}})
    members = [("dtcn", 3), ("dbo-dtcn", 3), ("dtcn", 7)]
    groups = np.array([0, 1, 2, 1, 0])
    currents = np.array([[0.0, 0, 0], [0.2, 0, 0], [0.0, 0.3, 0], [0.1, 0.1, 0], [0.0, -0.1, 0]])
    grouped = load_ensembles(root, members)
    assert [m for m, _ in grouped.predictor.stacks] == [[0, 2], [1]]
    grouped.predictor.set_groups(groups)
    grouped.current_ned = currents
    state = np.zeros((5, 12))
    state[:, 0] = 1.5
    grouped.reset(state)
    rud = np.linspace(-0.1, 0.1, 10).reshape(5, 2)
    steps = [grouped.step(rud) for _ in range(6)]
    for k, (method, seed) in enumerate(members):
        rows = np.flatnonzero(groups == k)
        alone = load_ensemble(root, method, seed=seed)
        alone.current_ned = currents[rows]
        alone.reset(state[rows])
        for full in steps:
            np.testing.assert_allclose(alone.step(rud[rows]), full[rows], rtol=1e-5, atol=1e-7)
    # a row that leaves the envelope is named by its member ensemble, not the whole group
    far = state.copy()
    far[3, 0] = 1e3
    with pytest.raises(PlantDiverged, match=r"^dbo-dtcn/s3 ensemble left its training envelope .*"
                                            r"\(batch 3\): u = 1000"):
        grouped.reset(far)
    with pytest.raises(ValueError, match="2 labels for 3 ensembles"):
        GroupedDTCNPredictor([load_predictor(root, m, s)[0] for m, s in members], ["a", "b"])
