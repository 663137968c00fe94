"""The peers (issue 30): PySINDy with control inputs and deepSI's SUBNET behind the one-step
predictor interface. SINDy: recovers a known sparse map in physical units, beats persistence one
step ahead on held-out manoeuvres, its fast path equals pysindy's own predict, JSON round trip,
a stable free run in the plant. SUBNET: the plant's step-by-step use equals deepSI's own
simulation, the latent state is encoded / stepped / subset as documented, save/load round trip,
training lowers the simulation error, no checkpoint is left in the home folder."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from synthetic import tiny_settings

from auvid.data.schema import STATE, write_dataset
from auvid.models.baselines import Persistence
from auvid.models.ensemble import EnsemblePlant
from auvid.models.features import SampleError, Windows, windows_of_test
from auvid.models.training import prepare

pytest.importorskip("pysindy")

from auvid.models.peers import (  # noqa: E402
    SindyPredictor,
    SindySettings,
    SubnetSettings,
    fit_sindy,
    load_sindy,
    save_sindy,
)

DOFS = ["u", "v", "w", "p", "q", "r"]


def settings_of(cls, key: str, **changes):
    """``cls`` with conf/'s ``train.<key>`` values (their one home), ``changes`` applied."""
    from auvid.config import compose
    from auvid.settings import from_section

    return replace(from_section(cls, compose([]).train[key], f"train.{key}"), **changes)


@pytest.fixture(scope="module")
def data(tiny_tables, tmp_path_factory, repo_root):
    """The tiny dataset's training data, every window (7 tests of 12 s, 6-sample windows)."""
    manifest, tables = tiny_tables
    folder = tmp_path_factory.mktemp("peers") / "denoised"
    write_dataset(folder, manifest, tables)
    cwd = os.getcwd()
    os.chdir(repo_root)
    try:
        model, train = tiny_settings(["train.window_stride=1"])
    finally:
        os.chdir(cwd)
    return prepare(folder, model, train)


@pytest.fixture(scope="module")
def validation(tiny_tables, data) -> Windows:
    """Every window of the three validation manoeuvres (never in the fit)."""
    from auvid.models.features import concat

    manifest, tables = tiny_tables
    return concat([windows_of_test(tables[n], data.inputs, data.dofs, data.window, n)
                   for n in manifest.names("validation")])


@pytest.fixture(scope="module")
def sindy(data) -> SindyPredictor:
    return fit_sindy(data, settings_of(SindySettings, "sindy"), seed=0)


def rmse(pred: np.ndarray, win: Windows) -> np.ndarray:
    return np.sqrt(np.mean((pred - win.nu_next) ** 2, axis=0))


# ---- SINDy -----------------------------------------------------------------------------------

def known_map_data() -> tuple[SimpleNamespace, dict]:
    """A 2-DOF system (u, r; rudder delta1) whose increment is a known sparse polynomial, as the
    fields of ``TrainingData`` that ``fit_sindy`` reads."""
    rng = np.random.default_rng(3)
    n, dt = 4000, 0.04
    u = 1.5 + 0.1 * rng.standard_normal(n)
    r = 0.1 * rng.standard_normal(n)
    d1 = 0.3 * rng.uniform(-1, 1, n)
    # per step: du = 0.01 - 0.005 u^2 + 0.02 r^2 ; dr = -0.03 r + 0.004 u d1 - 0.01 u r
    true = {"u": {"1": 0.01, "u^2": -0.005, "r^2": 0.02},
            "r": {"r": -0.03, "u delta1": 0.004, "u r": -0.01}}
    du = 0.01 - 0.005 * u ** 2 + 0.02 * r ** 2
    dr = -0.03 * r + 0.004 * u * d1 - 0.01 * u * r
    state = np.zeros((n, 12))
    state[:, STATE.index("u")], state[:, STATE.index("r")] = u, r
    rudders = np.stack([d1, np.zeros(n)], axis=1)
    nu = np.stack([u, r], axis=1)
    inc = np.stack([du, dr], axis=1)
    x = np.stack([u, r, d1], axis=1)[:, None, :]
    win = Windows(x=x, nu_now=nu, nu_next=nu + inc, test=np.zeros(n, int), k=np.arange(n),
                  state=state, rudders=rudders, increment=inc)
    data = SimpleNamespace(dofs=["u", "r"], inputs=["u", "r", "delta1"], dt=dt, window=1,
                           fit_windows=win, es_windows=win, tables={}, es_fraction=0.2)
    return data, true


def test_sindy_recovers_a_known_sparse_map_in_physical_units():
    data, true = known_map_data()
    model = fit_sindy(data, settings_of(SindySettings, "sindy", threshold=0.02, alpha=1e-8),
                      seed=None)
    assert model.controls == ["delta1"] and model.terms[:4] == ["1", "u", "r", "delta1"]
    coeffs = model.to_dict()["coefficients"]
    for dof, terms in true.items():
        assert set(coeffs[dof]) == set(terms), (dof, coeffs[dof])  # exactly the true support
        for term, c in terms.items():
            assert coeffs[dof][term] == pytest.approx(c, rel=1e-4)
    assert model.equations[0].startswith("u[k+1] - u[k] = ")
    assert "r^2" in model.equations[0] and "u delta1" in model.equations[1]
    # the printed equations of pysindy's model (RMS-scaled variables) are kept beside them
    assert len(model.equations_scaled) == 2 and "[k+1]" in model.equations_scaled[0]


def test_sindy_one_step_beats_persistence_on_held_out_manoeuvres(sindy, validation, data):
    pred = sindy.predict(validation.x, validation.state, validation.rudders)
    assert pred.shape == (len(validation.x), 6) and sindy.dofs == DOFS
    assert sindy.controls == ["phi", "theta", "delta1", "delta2"]
    ours = rmse(pred, validation)
    hold = rmse(Persistence(DOFS).predict(validation.x, validation.state, validation.rudders),
                validation)
    assert np.all(ours < hold), (ours, hold)  # every DOF
    assert np.median(ours / hold) < 0.5, (ours, hold)  # most of them by more than half
    for rows in (1, 3):
        assert sindy.predict(validation.x[:rows], validation.state[:rows],
                             validation.rudders[:rows]).shape == (rows, 6)
    assert sindy.info["fit_samples"] == len(data.fit_windows.x)
    assert set(sindy.info["es_one_step_rmse"]) == set(DOFS)


@pytest.mark.parametrize("discrete_time", [True, False])
def test_sindy_fast_predict_equals_pysindy_predict(data, validation, discrete_time):
    model = fit_sindy(data, settings_of(SindySettings, "sindy", discrete_time=discrete_time),
                      seed=0)
    assert model.equations[0].startswith("u[k+1] - u[k] = " if discrete_time else "du/dt = ")
    for rows in (slice(0, 3), slice(None)):
        args = (validation.x[rows], validation.state[rows], validation.rudders[rows])
        fast, lib = model.predict(*args), model.predict_library(*args)
        np.testing.assert_allclose(fast, lib, rtol=0, atol=1e-10)
        # ... and the physical coefficients of the saved dict give the same step (the
        # continuous model's derivative stepped by forward Euler)
        z = np.concatenate([args[1][:, [STATE.index(d) for d in model.dofs]],
                            args[1][:, [STATE.index(c) for c in ("phi", "theta")]], args[2]],
                           axis=1)
        mono = np.concatenate([z, np.ones((len(z), 1))], axis=1)[:, model.combos].prod(-1)
        step = mono @ model.physical_coefficients().T * (1.0 if discrete_time else data.dt)
        np.testing.assert_allclose(args[1][:, :6] + step, fast, rtol=0, atol=1e-10)


def test_sindy_json_round_trip_predicts_identically(sindy, validation, tmp_path):
    path = tmp_path / "sindy.json"
    save_sindy(sindy, path)
    d = json.loads(path.read_text())
    assert d["kind"] == "sindy" and d["terms"][0] == "1" and len(d["terms"]) == 66
    assert d["settings"] == {**settings_of(SindySettings, "sindy").__dict__}
    assert len(d["equations"]) == 6 and d["equations"][3].startswith("p[k+1] - p[k] = ")
    assert all(isinstance(c, float) for terms in d["coefficients"].values()
               for c in terms.values())
    loaded = load_sindy(path)
    args = (validation.x, validation.state, validation.rudders)
    np.testing.assert_array_equal(loaded.predict(*args), sindy.predict(*args))
    with pytest.raises(RuntimeError, match="fitted pysindy model"):
        loaded.predict_library(*args)
    with pytest.raises(ValueError, match="not a SINDy model"):
        SindyPredictor.from_dict({**d, "kind": "subnet"})


def test_sindy_subsample_is_seeded_and_settings_are_checked(data):
    a = fit_sindy(data, settings_of(SindySettings, "sindy", max_samples=500), seed=1)
    b = fit_sindy(data, settings_of(SindySettings, "sindy", max_samples=500), seed=1)
    c = fit_sindy(data, settings_of(SindySettings, "sindy", max_samples=500), seed=2)
    assert a.info["samples"] == 500 and a.info["fit_samples"] == len(data.fit_windows.x)
    np.testing.assert_array_equal(a.coef, b.coef)
    assert not np.array_equal(a.coef, c.coef)
    for bad in ({"degree": 0}, {"threshold": -1.0}, {"max_samples": 0}):
        with pytest.raises(ValueError, match=f"train.sindy.{next(iter(bad))}=.*greater than or equal to"):
            settings_of(SindySettings, "sindy", **bad)


def test_sindy_runs_free_in_the_plant(sindy, data, tiny_tables):
    """The default settings keep a zigzag and a vertical zigzag inside the training envelope to
    the end, closer to the data than holding the initial velocities in the manoeuvre's plane
    (roll, which every learned model of this study tracks worst, is not asserted)."""
    _, tables = tiny_tables
    for name, plane in (("hzz_10_10", ["u", "v", "r"]), ("vzz_10_10", ["u", "w", "q"])):
        frame = tables[name]
        st, rd = frame[list(STATE)].to_numpy(), frame[["delta1", "delta2"]].to_numpy()
        plant = EnsemblePlant(sindy, data.inputs, data.window, data.dt, data.envelope, DOFS)
        plant.reset(st[0], rd[0])
        out = np.array([st[0]] + [plant.step(rd[k]) for k in range(len(frame) - 1)])
        idx = [STATE.index(d) for d in plane]
        err = np.sqrt(np.mean((out[:, idx] - st[:, idx]) ** 2, axis=0))
        hold = np.sqrt(np.mean((st[0, idx] - st[:, idx]) ** 2, axis=0))
        assert np.all(np.isfinite(out))
        assert np.all(err < hold), (name, err, hold)


# ---- SUBNET (deepSI) -------------------------------------------------------------------------

SMALL = settings_of(SubnetSettings, "subnet", nx=6, hidden_nodes=24, T=15, n_its=150,
                    batch_size=64, val_freq=50)


@pytest.fixture(scope="module")
def subnet(data, tmp_path_factory):
    pytest.importorskip("deepSI")
    from auvid.models.peers import fit_subnet

    home = tmp_path_factory.mktemp("home")
    old = os.environ.get("HOME")
    os.environ["HOME"] = str(home)
    try:
        model = fit_subnet(data, SMALL, seed=0)
    finally:
        if old is None:
            del os.environ["HOME"]
        else:
            os.environ["HOME"] = old
    model.home = home
    return model


def test_subnet_trains_on_its_simulation_loss_and_leaves_no_checkpoint(subnet, data):
    assert subnet.dofs == DOFS and subnet.controls == ["phi", "theta", "delta1", "delta2"]
    assert subnet.lag == data.window
    val = subnet.info["nrms_val"]
    assert len(val) == SMALL.n_its // SMALL.val_freq + 1
    assert subnet.info["best_val_nrms"] < 0.7 * val[0]  # simulation NRMS of the tails fell
    assert "NRMS" in subnet.info["log"]  # deepSI's progress kept, not printed
    assert not (subnet.home / ".deepSI-checkpoints").exists() or \
        not any((subnet.home / ".deepSI-checkpoints").iterdir())


def test_subnet_plant_steps_equal_deepsi_simulation(subnet, data, tiny_tables):
    """Stepping ``predict`` the way ``EnsemblePlant`` does (its outputs fed back, window shifted)
    encodes once and then steps the latent state: the same outputs as deepSI's own
    ``SUBNET.forward`` over the same controls."""
    _, tables = tiny_tables
    frame = tables["hzz_10_10"]
    W, H = data.window, 40
    cols = [STATE.index(c) for c in ("phi", "theta")]
    st, rd = frame[list(STATE)].to_numpy(), frame[["delta1", "delta2"]].to_numpy()
    feats = frame[data.inputs].to_numpy()
    ctrl = np.concatenate([st[:, cols], rd], axis=1)  # the controls in the data, fed as they are
    subnet.reset()
    x = feats[None, :W].copy()
    state = st[None, W - 1].copy()
    out = []
    for k in range(W - 1, W - 1 + H):
        y = subnet.predict(x, state, rd[None, k])
        out.append(y[0])
        nxt = st[None, k + 1].copy()
        nxt[0, :6] = y[0]  # the plant: modelled DOFs from the model, the attitude as recorded
        f_next = feats[k + 1].copy()
        f_next[:6] = y[0]
        x = np.concatenate([x[:, 1:], f_next[None, None]], axis=1)
        state = nxt
    assert subnet.encoded == 1 and subnet.stepped == H - 1
    sim = subnet.simulate(feats[None, :W], ctrl[None, W - 1:W - 1 + H])[0]
    np.testing.assert_allclose(np.array(out), sim, rtol=1e-5, atol=1e-6)


def test_subnet_encodes_measured_windows_and_follows_the_plant(subnet, data, validation):
    subnet.reset()
    rows = slice(0, 5)
    args = (validation.x[rows], validation.state[rows], validation.rudders[rows])
    a = subnet.predict(*args)
    b = subnet.predict(*args)  # measured state, not the previous output: encoded again
    np.testing.assert_array_equal(a, b)
    assert subnet.encoded == 2 and subnet.stepped == 0 and a.shape == (5, 6)
    subnet.stateful = False  # a windowed one-step model: encodes even where a call continues
    try:
        y = subnet.predict(*args)
        nxt_state = args[1].copy()
        nxt_state[:, :6] = y
        subnet.predict(np.concatenate([args[0][:, 1:], args[0][:, -1:]], axis=1), nxt_state,
                       args[2])
        assert subnet.encoded == 4 and subnet.stepped == 0
    finally:
        subnet.stateful = True
    # in the plant: 3 rows, one dropped halfway (keep -> keep_rows)
    plant = EnsemblePlant(subnet, data.inputs, data.window, data.dt, data.envelope, DOFS)
    subnet.reset()
    plant.reset(validation.state[[0, 100, 200]], validation.rudders[[0, 100, 200]])
    for _ in range(5):
        plant.step(validation.rudders[[0, 100, 200]])
    plant.keep([0, 2])
    for _ in range(5):
        plant.step(validation.rudders[[0, 200]])
    assert subnet.encoded == 1 and subnet.stepped == 9
    assert np.all(np.isfinite(plant.state))


def test_subnet_save_load_round_trip(subnet, validation, tmp_path):
    from auvid.models.peers import load_subnet, save_subnet

    path = tmp_path / "subnet.pt"
    save_subnet(subnet, path)
    loaded = load_subnet(path)
    subnet.reset()
    args = (validation.x[:7], validation.state[:7], validation.rudders[:7])
    np.testing.assert_array_equal(loaded.predict(*args), subnet.predict(*args))
    assert loaded.info["nrms_val"] == subnet.info["nrms_val"]


def test_subnet_refuses_impossible_settings(data):
    pytest.importorskip("deepSI")
    from auvid.models.peers import fit_subnet

    with pytest.raises(SampleError, match="longer than the model window"):
        fit_subnet(data, replace(SMALL, lag=data.window + 1), seed=0)
    with pytest.raises(SampleError, match="lag \\+ T"):
        fit_subnet(data, replace(SMALL, T=10_000), seed=0)
    with pytest.raises(ValueError, match=r"train.subnet.T=0: Input should be greater than or equal to 1"):
        replace(SMALL, T=0)
