"""The surface ship's manoeuvring model: least squares recovers a known model's coefficients, the
predictor interface matches the baselines, save/load round-trips, bad terms and data are named."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from auvid.data.schema import STATE
from auvid.models.maneuvering import (
    ManeuveringError,
    ManeuveringModel,
    fit_maneuvering,
    free_run,
    load_maneuvering,
    parse_term,
    save_maneuvering,
)
from auvid.settings import from_section
from auvid.vehicle.kinematics import eta_dot
from auvid.vehicle.vessel import Vessel

REPO = Path(__file__).resolve().parents[2]
KVLCC2 = from_section(Vessel, yaml.safe_load((REPO / "conf/vehicle/kvlcc2.yaml").read_text()),
                      "vehicle")
TERMS = {d: list(t) for d, t in KVLCC2.maneuvering.terms.items()}
# A known model with the terms of conf/vehicle/kvlcc2.yaml (values of the order a fit to the MARIN
# KVLCC2 tests gives; stable over the manoeuvres below).
TRUE = {
    "u": [-6.0e-3, 2.0e-5, -1.29e-3, -4.43, -3.12, -1.09, -7.27e-2, -6.84],
    "v": [2.2e-3, -0.461, -0.248, 5.1e-2, 3.77, -4.7e-2, -28.9, -36.2, -21.2, -4.62, 0.234, -1.0e-5,
          -0.123],
    "p": [-7.0e-3, 1.82, 0.740, -2.97, -52.3, -0.104, -213.0, -419.0, -261.0, -56.0, 0.363, -1.6e-4,
          1.12],
    "r": [1.06e-2, -2.44, -1.78, -0.259, -13.2, 1.85e-2, 47.6, -7.49, -27.2, -8.68, -0.775, -7.0e-5,
          6.1e-3],
}
DT = 0.5


def known_model(dofs=("u", "v", "p", "r"), terms=TERMS, true=TRUE) -> ManeuveringModel:
    return ManeuveringModel(dofs=list(dofs), terms={d: terms[d] for d in dofs},
                            coefficients={d: np.array(true[d]) for d in dofs},
                            length_m=KVLCC2.length_m, gravity=KVLCC2.gravity, dt=DT,
                            min_speed_mps=0.5, n_nominal_rps=None)


def simulate(model, kind: str, rudder_deg: float, n_rps: float, seconds: float = 700.0,
             check_deg: float = 0.0, rate_deg_s: float = 2.3) -> pd.DataFrame:
    """A zigzag or turning test of ``model`` itself (forward Euler, rate-limited rudder)."""
    steps = int(seconds / DT)
    state = np.zeros(12)
    state[0] = 7.97
    rows, delta, cmd = [], 0.0, np.deg2rad(rudder_deg)
    idx = [STATE.index(d) for d in model.dofs]
    for _ in range(steps + 1):
        psi = state[11]
        if kind == "hzz" and abs(psi) >= np.deg2rad(check_deg) and np.sign(-psi) == np.sign(cmd):
            cmd = -cmd  # positive rudder turns to port (psi decreasing)
        delta += np.clip(cmd - delta, -np.deg2rad(rate_deg_s) * DT, np.deg2rad(rate_deg_s) * DT)
        rows.append([*state, delta, n_rps])
        nxt = state.copy()
        nxt[idx] = model.predict(None, state[None], np.array([[delta, 0.0]]), np.array([n_rps]))[0]
        e0 = eta_dot(state[6:], state[:6])
        nxt[6:] = state[6:] + 0.5 * DT * (e0 + eta_dot(state[6:] + DT * e0, nxt[:6]))
        state = nxt
    frame = pd.DataFrame(rows, columns=[*STATE, "delta1", "n"])
    frame.insert(0, "t", np.arange(len(frame)) * DT)
    frame["delta2"] = 0.0
    return frame.drop(columns=[c for c in ("w", "q", "p") if c not in model.dofs])


def campaign(model):
    return [simulate(model, "hzz", 20, 1.53, check_deg=20), simulate(model, "hzz", -10, 1.3, check_deg=10),
            simulate(model, "turning", 35, 1.53), simulate(model, "turning", -25, 1.7)]


def fit_settings(**over):
    return dataclasses.replace(KVLCC2.maneuvering, **{"ridge": 0.0, "derivative_halfwidth": 1, **over})


def test_least_squares_recovers_the_coefficients_of_a_known_model():
    truth = known_model()
    tables = campaign(truth)
    assert all(np.isfinite(f[["u", "v", "p", "r"]].to_numpy()).all() for f in tables)
    assert min(f["u"].min() for f in tables) < 5.0  # the turns lose speed: u, v, r, p all excited
    fitted = fit_maneuvering(tables, ["u", "v", "p", "r"], fit_settings(), KVLCC2.length_m,
                             KVLCC2.gravity, DT)
    for d in truth.dofs:
        np.testing.assert_allclose(fitted.coefficients[d], truth.coefficients[d], rtol=1e-5,
                                   atol=1e-9, err_msg=d)
    # and it reproduces a manoeuvre it was not fitted on, free running
    other = simulate(truth, "hzz", 15, 1.45, check_deg=5)
    run = free_run(fitted, other)
    assert run.stopped is None and run.steps == len(other) - 1
    np.testing.assert_allclose(run.frame[["u", "v", "p", "r", "psi"]], other[["u", "v", "p", "r", "psi"]],
                               atol=1e-6)


def test_three_dof_model_without_roll():
    terms = {d: [t for t in TERMS[d] if not parse_term(t).variables & {"p", "phi"}]
             for d in ("u", "v", "r")}
    keep = {d: [c for t, c in zip(TERMS[d], TRUE[d], strict=True) if t in terms[d]]
            for d in ("u", "v", "r")}
    truth = known_model(("u", "v", "r"), terms, keep)
    tables = campaign(truth)
    assert "p" not in tables[0].columns
    fitted = fit_maneuvering(tables, ["u", "v", "r"], fit_settings(terms=terms), KVLCC2.length_m,
                             KVLCC2.gravity, DT)
    assert fitted.dofs == ["u", "v", "r"]
    for d in fitted.dofs:
        np.testing.assert_allclose(fitted.coefficients[d], truth.coefficients[d], rtol=1e-5, atol=1e-9)


def test_noisy_data_need_the_smoothed_derivative():
    """With sensor noise the plain forward difference (h = 1) gives a model that diverges; the
    central difference over +-5 samples recovers the yaw derivatives and the free run."""
    from auvid.evaluation.metrics import r2

    truth = known_model()
    rng = np.random.default_rng(0)
    noisy = []
    for frame in campaign(truth):
        f = frame.copy()
        for col, std in (("u", 0.01), ("v", 0.01), ("r", 2e-5), ("p", 2e-5)):
            f[col] += rng.normal(0, std, len(f))
        noisy.append(f)
    other = simulate(truth, "hzz", 15, 1.45, check_deg=5)
    plain = fit_maneuvering(noisy, ["u", "v", "p", "r"], fit_settings(ridge=1e-6), KVLCC2.length_m,
                            KVLCC2.gravity, DT)
    assert free_run(plain, other).stopped is not None
    fitted = fit_maneuvering(noisy, ["u", "v", "p", "r"], fit_settings(derivative_halfwidth=5, ridge=1e-6),
                             KVLCC2.length_m, KVLCC2.gravity, DT)
    for term in ("v", "r", "delta"):  # N_v', N_r', N_delta' within 5 %
        i = TERMS["r"].index(term)
        assert fitted.coefficients["r"][i] == pytest.approx(truth.coefficients["r"][i], rel=0.05), term
    run = free_run(fitted, other)
    assert run.stopped is None
    assert min(r2(other[c], run.frame[c]) for c in ("u", "v", "r", "psi")) > 0.98


def test_predictor_interface_and_json_round_trip(tmp_path):
    model = known_model()
    frame = campaign(model)[0].iloc[:5]
    state = np.stack([frame[c] if c in frame else np.zeros(5) for c in STATE], axis=1)
    rudders = frame[["delta1", "delta2"]].to_numpy()
    nxt = model.predict(None, state, rudders, frame["n"].to_numpy())
    assert nxt.shape == (5, 4)  # (B, D): the next u, v, p, r
    # the propeller from the window's last sample when the model knows the window's inputs
    with_inputs = dataclasses.replace(model, inputs=["u", "v", "n"])
    x = np.zeros((5, 3, 3))
    x[:, -1, 2] = frame["n"]
    np.testing.assert_allclose(with_inputs.predict(x, state, rudders), nxt)
    save_maneuvering(model, tmp_path / "maneuvering.json")
    again = load_maneuvering(tmp_path / "maneuvering.json")
    np.testing.assert_allclose(again.predict(None, state, rudders, frame["n"].to_numpy()), nxt)
    assert again.dofs == model.dofs and again.terms == model.terms
    with pytest.raises(ManeuveringError, match="uses the propeller speed n: give it"):
        model.predict(None, state, rudders)


@pytest.mark.parametrize("text, message", [
    ("v*s", r"term 'v\*s': 's' is not a variable"),
    ("v**2", r"term 'v\*\*2': '' is not a variable"),
    ("sin(v)", r"'sin\(v\)' is not a variable"),
])
def test_bad_terms_are_named(text, message):
    with pytest.raises(ManeuveringError, match=message):
        parse_term(text)
    assert parse_term("abs(v)*v^3").factors == (("v", 1, True), ("v", 3, False))


def test_terms_the_data_cannot_feed_are_refused():
    truth = known_model()
    tables = [f.drop(columns=["p"]) for f in campaign(truth)[:1]]
    with pytest.raises(ManeuveringError, match=r"vehicle.maneuvering.terms.v: term 'p' needs roll \(p, phi\), "
                                               r"which the data "
                                               r"lack \(DOFs \['u', 'v', 'r'\]\); drop it"):
        fit_maneuvering(tables, ["u", "v", "r"], fit_settings(), KVLCC2.length_m, KVLCC2.gravity, DT)
    tables = [f.drop(columns=["n"]) for f in campaign(truth)[:1]]
    with pytest.raises(ManeuveringError, match=r"vehicle.maneuvering.terms.u: term 'n\*n' needs "
                                               r"the propeller speed n"):
        fit_maneuvering(tables, ["u", "v", "p", "r"], fit_settings(), KVLCC2.length_m,
                        KVLCC2.gravity, DT)
    slow = campaign(truth)[:1]
    slow[0].loc[10, ["u", "v"]] = 0.1
    with pytest.raises(ManeuveringError, match=r"speed U = 0.141 m/s at row 10 is below "
                                               r"maneuvering.min_speed_mps = 0.5"):
        fit_maneuvering(slow, ["u", "v", "p", "r"], fit_settings(), KVLCC2.length_m, KVLCC2.gravity, DT)
    with pytest.raises(ManeuveringError, match=r"needs at least u, v, r"):
        fit_maneuvering(slow, ["u", "r"], fit_settings(), KVLCC2.length_m, KVLCC2.gravity, DT)
