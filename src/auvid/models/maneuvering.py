"""The standard manoeuvring model, fitted by least squares from free-running tests.

Abkowitz-style polynomial regressors (Abkowitz 1964) in the prime system of SNAME (1950), on the
DOFs the data have: a surface ship's 3-DOF surge-sway-yaw, or 4-DOF with roll; an underwater
vehicle's six (the grey-box backbone of ``auvid.models.hybrid``). Per DOF, in acceleration form::

    u_dot = U^2/L   * sum_j a_uj f_j'      (v, w alike)
    r_dot = U^2/L^2 * sum_j a_rj f_j'      (p, q alike)

with U = sqrt(u^2 + v^2 + w^2) and each f_j' a product of the prime variables u' = u/U, v' = v/U,
w' = w/U, p' = pL/U, q' = qL/U, r' = rL/U, phi, theta, delta (rudder, rad), ds (stern planes, rad),
n' = nL/U (propeller) and gl = gL/U^2 (for restoring moments and constant forces, which do not
grow with U^2). Written in forces, M nu_dot = tau(nu, delta, n),
a constant mass matrix M (rigid body and added mass) only mixes the rows, so with the same terms
in the coupled rows the acceleration form is the same model, and its least-squares fit needs no
mass, inertia or added mass. Discrete one-step form, as the other baselines::

    nu_{k+1} = nu_k + h nu_dot(nu_k, phi_k, delta_k, n_k)                    # forward Euler

``ManeuveringModel.predict(x, state, rudders)`` has the interface of ``auvid.models.baselines``
(next body velocities of the modelled DOFs); ``free_run`` feeds a model its own predictions over
a whole test, with the recorded rudder and propeller inputs. Numpy; ``prime_variables``,
``design`` and ``Term`` also take torch tensors (the hybrid's training).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvid.data.schema import STATE

VARIABLES = ("u", "v", "w", "r", "p", "q", "phi", "theta", "delta", "ds", "n", "gl")
DOFS = ("u", "v", "w", "p", "q", "r")
LENGTH_POWER = {"u": 1, "v": 1, "w": 1, "p": 2, "q": 2, "r": 2}  # nu_dot = U^2 / L^k * f'
# variables that only a vehicle modelling these DOFs has
NEEDS = {"p": "p", "phi": "p", "w": "w", "q": "q", "theta": "q", "ds": "w"}
_NEEDS_TEXT = {"p": "roll (p, phi)", "w": "heave (w, ds)", "q": "pitch (q, theta)"}
_FACTOR = re.compile(r"^(?:abs\((?P<abs>[a-z]+)\)|(?P<name>[a-z]+))(?:\^(?P<pow>[1-9]))?$")


class ManeuveringError(ValueError):
    """Impossible terms or data for the manoeuvring model; the message names the term or row."""


# ---- regressors ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Term:
    """One monomial regressor, e.g. ``v*r*r`` or ``abs(v)*v``; ``1`` is the constant."""

    text: str
    factors: tuple[tuple[str, int, bool], ...]  # (variable, power, absolute value)

    @property
    def variables(self) -> set[str]:
        return {name for name, _, _ in self.factors}

    def __call__(self, values: dict) -> np.ndarray:
        """The regressor on ``values`` (numpy arrays or torch tensors alike)."""
        first = next(iter(values.values()))
        out = first * 0.0 + 1.0
        for name, power, absolute in self.factors:
            x = values[name]
            out = out * abs(x) ** power if absolute else out * x ** power
        return out


def parse_term(text: str) -> Term:
    """``"u*u*delta"``, ``"v^3"``, ``"abs(v)*v"``, ``"1"`` -> ``Term``."""
    compact = str(text).replace(" ", "")
    if compact == "1":
        return Term("1", ())
    factors = []
    for part in compact.split("*"):
        m = _FACTOR.match(part)
        name = m and (m["abs"] or m["name"])
        if not m or name not in VARIABLES:
            raise ManeuveringError(f"term {text!r}: {part!r} is not a variable {list(VARIABLES)} "
                                   "(optionally abs(x) or x^k), joined by '*'")
        factors.append((name, int(m["pow"] or 1), m["abs"] is not None))
    return Term(compact, tuple(factors))


def _xp(a):
    """The array library of ``a``: torch for a tensor, else numpy (torch imported only then)."""
    return __import__("torch") if type(a).__module__.startswith("torch") else np


def prime_variables(state, delta, n, length: float, gravity: float, min_speed: float,
                    ds=None) -> dict:
    """The prime-system variables of ``state`` (B, 12) [SNAME 1950 non-dimensionalisation], with
    U = sqrt(u^2 + v^2 + w^2). Numpy arrays, or torch tensors (in training: there U is floored at
    ``min_speed`` instead of refused). ``ds``: the stern planes (delta2), where modelled."""
    xp = _xp(state)
    torch_ = xp is not np
    u, v, w = state[:, STATE.index("u")], state[:, STATE.index("v")], state[:, STATE.index("w")]
    U = xp.hypot(xp.hypot(u, v), w)  # hypot(a, 0) = |a|: a ship's U is hypot(u, v) exactly
    if torch_:
        U = xp.clamp(U, min=min_speed)
    else:
        slow = np.flatnonzero(~(U >= min_speed))
        if slow.size:
            raise ManeuveringError(f"speed U = {U[slow[0]]:.3g} m/s at row {int(slow[0])} is below "
                                   f"maneuvering.min_speed_mps = {min_speed:g} (the prime system "
                                   "divides by U)")
    out = {"u": u / U, "v": v / U, "r": state[:, STATE.index("r")] * length / U,
           "p": state[:, STATE.index("p")] * length / U, "phi": state[:, STATE.index("phi")],
           "delta": delta if torch_ else np.asarray(delta, dtype=float),
           "gl": gravity * length / U ** 2}
    out.update(w=w / U, q=state[:, STATE.index("q")] * length / U,
               theta=state[:, STATE.index("theta")])
    if ds is not None:
        out["ds"] = ds if torch_ else np.asarray(ds, dtype=float)
    if n is not None:
        out["n"] = (n if torch_ else np.asarray(n, dtype=float)) * length / U
    return out


def speed_squared(state):
    """U^2 = u^2 + v^2 + w^2 of ``state`` (B, 12), as ``prime_variables`` has U."""
    xp = _xp(state)
    return xp.hypot(xp.hypot(state[:, 0], state[:, 1]), state[:, 2]) ** 2


def _needed_dofs(term: Term) -> set[str]:
    """The DOFs a vehicle must model for ``term``'s variables (``NEEDS``)."""
    return {NEEDS[v] for v in term.variables if v in NEEDS}


def _check_terms(terms: dict[str, list[Term]], dofs: list[str], has_n: bool) -> None:
    for dof in dofs:
        if dof not in terms:
            raise ManeuveringError(f"maneuvering.terms has no entry for DOF {dof!r} (the data "
                                   f"have {dofs})")
        for term in terms[dof]:
            lacking = sorted(_needed_dofs(term) - set(dofs))
            if lacking:
                raise ManeuveringError(f"vehicle.maneuvering.terms.{dof}: term {term.text!r} "
                                       f"needs {' and '.join(_NEEDS_TEXT[d] for d in lacking)}, "
                                       f"which the data lack (DOFs {dofs}); drop it")
            if "n" in term.variables and not has_n:
                raise ManeuveringError(f"vehicle.maneuvering.terms.{dof}: term {term.text!r} "
                                       "needs the propeller speed n, which the data lack; drop "
                                       "it or import column n")


def usable_terms(terms: dict, dofs: list[str]) -> tuple[dict, list[str]]:
    """``terms`` (DOF -> term texts) restricted to ``dofs``, without the terms that need a DOF the
    data lack; and the dropped terms, as ``dof: term``."""
    kept, dropped = {}, []
    for dof, texts in terms.items():
        if dof not in dofs:
            continue
        kept[dof] = []
        for text in texts:
            if _needed_dofs(parse_term(text)) <= set(dofs):
                kept[dof].append(text)
            else:
                dropped.append(f"{dof}: {text}")
    return kept, dropped


def design(terms: list[Term], values: dict) -> np.ndarray:
    """(B, K) regressors (numpy) or tensor (torch) of ``terms``."""
    return _xp(next(iter(values.values()))).stack([t(values) for t in terms], 1)


# ---- the model ----------------------------------------------------------------------------------

@dataclass
class ManeuveringModel:
    """Fitted coefficients per DOF; ``predict`` steps the body velocities of ``dofs``."""

    dofs: list[str]
    terms: dict[str, list[str]]
    coefficients: dict[str, np.ndarray]
    length_m: float
    gravity: float
    dt: float
    min_speed_mps: float
    n_nominal_rps: float | None  # the propeller speed used when a step is given none
    inputs: list[str] | None = None  # names of the window's features, to read n from x
    name: str = "maneuvering"

    def __post_init__(self):
        self._terms = {d: [parse_term(t) for t in self.terms[d]] for d in self.dofs}
        self._dof_index = [STATE.index(d) for d in self.dofs]
        self.uses_n = any("n" in t.variables for d in self.dofs for t in self._terms[d])
        self.uses_ds = any("ds" in t.variables for d in self.dofs for t in self._terms[d])

    def nu_dot(self, state: np.ndarray, delta: np.ndarray, n: np.ndarray | None,
               ds: np.ndarray | None = None, coefficients: dict | None = None) -> np.ndarray:
        """(B, D) body accelerations of ``dofs`` at ``state`` (B, 12), rudder ``delta`` (B,) and
        stern planes ``ds`` (B,, where the terms use them). Numpy arrays, or torch tensors with
        ``coefficients`` (DOF -> tensor) in place of the fitted arrays and ``n`` given where
        the terms use it."""
        if self.uses_n and n is None:
            if self.n_nominal_rps is None:
                raise ManeuveringError("the model uses the propeller speed n: give it")
            n = np.full(len(state), self.n_nominal_rps)
        values = prime_variables(state, delta, n if self.uses_n else None, self.length_m,
                                 self.gravity, self.min_speed_mps, ds)
        U2 = speed_squared(state)
        coefficients = self.coefficients if coefficients is None else coefficients
        return _xp(state).stack([U2 / self.length_m ** LENGTH_POWER[d]
                                 * (design(self._terms[d], values) @ coefficients[d])
                                 for d in self.dofs], 1)

    def predict(self, x, state, rudders, n=None) -> np.ndarray:
        """Next body velocities (B, D): one forward-Euler step of ``dt``. The propeller speed is
        ``n`` (B,), else the window's last ``n`` when ``inputs`` has it, else ``n_nominal_rps``."""
        state = np.asarray(state, dtype=float)
        if n is None and self.inputs and "n" in self.inputs and x is not None:
            n = np.asarray(x)[:, -1, self.inputs.index("n")]
        rudders = np.asarray(rudders, dtype=float)
        ds = rudders[:, 1] if self.uses_ds else None
        return state[:, self._dof_index] + self.dt * self.nu_dot(state, rudders[:, 0], n, ds)

    def to_dict(self) -> dict:
        return {"family": "maneuvering", "dofs": self.dofs, "length_m": self.length_m,
                "gravity": self.gravity, "dt": self.dt, "min_speed_mps": self.min_speed_mps,
                "n_nominal_rps": self.n_nominal_rps, "inputs": self.inputs,
                "coefficients": {d: dict(zip(self.terms[d], map(float, self.coefficients[d]),
                                             strict=True)) for d in self.dofs}}

    @classmethod
    def from_dict(cls, d: dict) -> ManeuveringModel:
        coeffs = d["coefficients"]
        return cls(dofs=list(d["dofs"]), terms={k: list(v) for k, v in coeffs.items()},
                   coefficients={k: np.array(list(v.values()), dtype=float)
                                 for k, v in coeffs.items()},
                   length_m=float(d["length_m"]), gravity=float(d["gravity"]), dt=float(d["dt"]),
                   min_speed_mps=float(d["min_speed_mps"]), n_nominal_rps=d["n_nominal_rps"],
                   inputs=d.get("inputs"))


def save_maneuvering(model: ManeuveringModel, path: Path) -> None:
    Path(path).write_text(json.dumps(model.to_dict(), indent=2) + "\n")


def load_maneuvering(path: Path) -> ManeuveringModel:
    return ManeuveringModel.from_dict(json.loads(Path(path).read_text()))


# ---- least squares ------------------------------------------------------------------------------

def state_of(frame) -> np.ndarray:
    """(N, 12) state of a schema table; absent DOFs and attitudes are 0."""
    return np.stack([frame[c].to_numpy(dtype=float) if c in frame.columns
                     else np.zeros(len(frame)) for c in STATE], axis=1)


def derivative_target(nu: np.ndarray, dt: float, halfwidth: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows k and the derivative estimate at each, (nu_{k+h} - nu_{k+1-h}) / ((2h - 1) dt): the
    forward difference for h = 1 (what the Euler step predicts), less noisy for larger h."""
    h = int(halfwidth)
    ks = np.arange(h - 1, len(nu) - h)
    return ks, (nu[ks + h] - nu[ks + 1 - h]) / ((2 * h - 1) * dt)


def fit_maneuvering(tables: list, dofs: list[str], settings, length_m: float, gravity: float,
                    dt: float, inputs: list[str] | None = None) -> ManeuveringModel:
    """Least squares of the non-dimensional accelerations on each DOF's terms.

    ``tables``: schema DataFrames (the training tests, sampled every ``dt``); ``settings``: a
    ``auvid.vehicle.vessel.ManeuveringSettings``. A ridge penalty ``settings.ridge`` x N on the
    standardised regressors keeps directions the tests never excite at 0.
    """
    dofs = [d for d in DOFS if d in dofs]
    if not {"u", "v", "r"} <= set(dofs):
        raise ManeuveringError(f"the manoeuvring model needs at least u, v, r; the data have {dofs}")
    terms = {d: [parse_term(t) for t in settings.terms[d]] for d in dofs if d in settings.terms}
    has_n = all("n" in f.columns for f in tables)
    _check_terms(terms, dofs, has_n)
    rows, targets = [], []
    n_all = []
    for frame in tables:
        state = state_of(frame)
        ks, d = derivative_target(state[:, [STATE.index(c) for c in dofs]], dt,
                                  settings.derivative_halfwidth)
        n = frame["n"].to_numpy(dtype=float) if has_n else None
        ds = frame["delta2"].to_numpy(dtype=float)[ks] if "delta2" in frame.columns else None
        values = prime_variables(state[ks], frame["delta1"].to_numpy(dtype=float)[ks],
                                 None if n is None else n[ks], length_m, gravity,
                                 settings.min_speed_mps, ds)
        U2 = speed_squared(state[ks])
        rows.append(values)
        targets.append(d * np.array([length_m ** LENGTH_POWER[c] for c in dofs]) / U2[:, None])
        if n is not None:
            n_all.append(n)
    values = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    y = np.concatenate(targets)
    coefficients = {}
    for i, d in enumerate(dofs):
        X = design(terms[d], values)
        coefficients[d] = _ridge(X, y[:, i], settings.ridge)
    return ManeuveringModel(dofs=dofs, terms={d: [t.text for t in terms[d]] for d in dofs},
                            coefficients=coefficients, length_m=float(length_m),
                            gravity=float(gravity), dt=float(dt),
                            min_speed_mps=float(settings.min_speed_mps),
                            n_nominal_rps=float(np.median(np.concatenate(n_all))) if n_all else None,
                            inputs=inputs)


def _ridge(X: np.ndarray, y: np.ndarray, alpha: float) -> np.ndarray:
    """argmin |X a - y|^2 + alpha N |S a|^2 with S the regressors' standard deviations (the
    constant column unpenalised)."""
    scale = X.std(0)
    const = scale <= 1e-12
    scale = np.where(const, np.where(np.abs(X[0]) > 0, np.abs(X[0]), 1.0), scale)
    Xs = X / scale
    penalty = alpha * len(X) * np.diag(np.where(const, 0.0, 1.0))
    return np.linalg.lstsq(Xs.T @ Xs + penalty, Xs.T @ y, rcond=None)[0] / scale


# ---- free running -------------------------------------------------------------------------------

@dataclass
class FreeRun:
    """A free-running simulation of one test: the predicted table, how far it got and why."""

    frame: object  # DataFrame: t, the modelled DOFs, phi, psi, x, y
    steps: int  # steps completed (rows - 1 when it ran to the end)
    stopped: str | None  # reason it stopped early, or None


def free_run(model: ManeuveringModel, frame, max_roll_deg: float = 60.0) -> FreeRun:
    """Feed ``model`` its own predictions over the whole test ``frame``, with the recorded rudder
    and propeller; attitude and position follow from the kinematics (trapezoidal rule on
    eta_dot = J(eta) nu, Fossen 2021 Eq. 2.40, with w = q = 0 and theta = 0 for a surface ship).
    Stops early (reason in ``stopped``) when the state is no longer finite, the speed drops
    below the model's minimum or the roll exceeds ``max_roll_deg``."""
    import pandas as pd

    from auvid.vehicle.kinematics import eta_dot

    rec = state_of(frame)
    delta = frame["delta1"].to_numpy(dtype=float)
    n = frame["n"].to_numpy(dtype=float) if "n" in frame.columns else None
    idx = [STATE.index(d) for d in model.dofs]
    out = np.full_like(rec, np.nan)
    state = rec[0].copy()
    for k in range(6):
        if STATE[k] not in model.dofs:
            state[k] = 0.0
    state[8], state[10] = rec[0, 8], 0.0
    if "p" not in model.dofs:
        state[9] = 0.0
    out[0] = state
    stopped = None
    steps = len(rec) - 1
    for k in range(len(rec) - 1):
        nxt = state.copy()
        try:
            nxt[idx] = model.predict(None, state[None], np.array([[delta[k], 0.0]]),
                                     None if n is None else n[k:k + 1])[0]
        except ManeuveringError as exc:
            stopped, steps = f"step {k}: {exc}", k
            break
        e0 = eta_dot(state[6:], state[:6])
        nxt[6:] = state[6:] + 0.5 * model.dt * (e0 + eta_dot(state[6:] + model.dt * e0, nxt[:6]))
        if not np.all(np.isfinite(nxt)):
            stopped, steps = f"step {k + 1}: the state is not finite", k
            break
        if abs(nxt[9]) > np.deg2rad(max_roll_deg):
            stopped, steps = f"step {k + 1}: roll {np.rad2deg(nxt[9]):.1f} deg beyond {max_roll_deg:g}", k + 1
            out[k + 1] = nxt
            break
        out[k + 1] = state = nxt
    cols = ["t", *model.dofs, "phi", "psi", "x", "y"]
    table = {"t": frame["t"].to_numpy(dtype=float)}
    table.update({c: out[:, STATE.index(c)] for c in cols[1:]})
    return FreeRun(pd.DataFrame(table)[cols], steps, stopped)
