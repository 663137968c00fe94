"""One-step predictors: the DTCN ensemble and the baselines, behind one interface.

Every predictor maps the current window of raw inputs ``x (B, W, F)``, the current 12-state
``state (B, 12)`` and the rudders ``rudders (B, 2)`` to the next values of the modelled DOFs
``(B, D)``. The same object serves one-step evaluation (all windows of a test at once) and
free-running simulation (``EnsemblePlant``, one step per call).

Baselines (issue 4, item 3):

* ``persistence`` - nu_{k+1} = nu_k, the floor every one-step claim must beat.
* ``arx`` - a linear ARX model: ridge regression of the increment on the last ``history`` samples.
* ``svr`` - epsilon-SVR (RBF) per DOF on the same features, fitted on a seeded random subsample of
  ``max_samples`` windows (kernel SVR training is quadratic in the samples).
* ``rf`` - random forest per DOF on the same features.
* ``mechanistic`` - classical parametric identification: Fossen's model (Eq. 5) in its discrete
  form (Eq. 6), nu_{k+1} = nu_k + h M^-1 (Phi(nu, delta) theta + b - C_RB(nu) nu - g(eta)), with the
  mass matrix, C_RB and g(eta) from the vehicle's parameters and the hydrodynamic coefficients
  theta of every DOF (the terms of ``auvid.vehicle.model.TERMS``) plus a propulsion bias b fitted
  by least squares to the training samples. It has the simulator's own structure.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvid.data.schema import STATE
from auvid.models.features import Scaler, Windows, target_of

DOF_INDEX = {d: STATE.index(d) for d in STATE[:6]}


def to_next(y_phys: np.ndarray, state: np.ndarray, dofs: list[str], target: str) -> np.ndarray:
    if target == "increment":
        return state[:, [DOF_INDEX[d] for d in dofs]] + y_phys
    return y_phys


class Persistence:
    name = "persistence"

    def __init__(self, dofs: list[str]):
        self.dofs = list(dofs)

    def predict(self, x, state, rudders) -> np.ndarray:
        return state[:, [DOF_INDEX[d] for d in self.dofs]].copy()


class DTCNPredictor:
    """The six per-DOF DTCNs run as one stacked network in inference mode.

    Batches of up to ``numpy_max_batch`` rows (a free-running simulation steps one to a few rows
    thousands of times) go through ``auvid.models.engine.NumpyDTCN``, where PyTorch's per-operator
    overhead would cost more than the arithmetic; larger ones (one-step evaluation of whole tests)
    through the ``StackedDTCN`` module. ``engine=False`` keeps every batch on the module.
    """

    numpy_max_batch: int = 6

    def __init__(self, name: str, models: list, dofs: list[str], scaler: Scaler, target: str,
                 engine: bool = True):
        import torch

        from auvid.models.engine import NumpyDTCN
        from auvid.models.stack import StackedDTCN

        self.name, self.dofs, self.scaler, self.target = name, list(dofs), scaler, target
        self.models = models
        self.stacked = StackedDTCN(models).eval()
        self.engine = NumpyDTCN(self.stacked.weights(), [m.cfg for m in models]) if engine else None
        self._torch = torch
        self._y_std = scaler.y_std.astype(np.float64)
        self._y_mean = scaler.y_mean.astype(np.float64)

    def network(self, x_scaled: np.ndarray) -> np.ndarray:
        """The stacked models' scaled outputs (B, D) of scaled windows (B, W, F)."""
        if self.engine is not None and len(x_scaled) <= self.numpy_max_batch:
            return self.engine(x_scaled)
        torch = self._torch
        with torch.inference_mode():
            return self.stacked(torch.from_numpy(x_scaled)).numpy()

    def predict(self, x, state, rudders) -> np.ndarray:
        out = self.network(self.scaler.x(x)).astype(np.float64)
        return to_next(out * self._y_std + self._y_mean, state, self.dofs, self.target)


def window_features(x_scaled: np.ndarray, history: int) -> np.ndarray:
    """Flattened last ``history`` samples of a scaled window: the classical learners' features."""
    return x_scaled[:, -history:].reshape(len(x_scaled), -1)


class WindowRegressor:
    """Per-DOF scikit-learn regressors (ARX, SVR, RF) on flattened recent samples."""

    def __init__(self, name: str, regressors: dict, dofs: list[str], scaler: Scaler, target: str,
                 history: int):
        self.name, self.regressors, self.dofs = name, regressors, list(dofs)
        self.scaler, self.target, self.history = scaler, target, int(history)

    def predict(self, x, state, rudders) -> np.ndarray:
        feats = window_features(self.scaler.x(x), self.history)
        y = np.stack([regressor_predict(self.regressors[d], feats) for d in self.dofs], axis=1)
        return to_next(y * self.scaler.y_std + self.scaler.y_mean, state, self.dofs, self.target)


def regressor_predict(reg, feats: np.ndarray) -> np.ndarray:
    """``reg.predict(feats)`` without scikit-learn's per-call overhead where that is safe.

    A free-running simulation predicts a few rows per step; there the input validation and the
    joblib dispatch of one call per tree dominate (tens of ms per forest). Same arithmetic: a
    forest is the mean of its trees summed in order, ridge is ``X @ coef + intercept``.
    """
    from sklearn.ensemble import RandomForestRegressor
    from sklearn.linear_model import Ridge

    if type(reg) is RandomForestRegressor and getattr(reg, "n_outputs_", 1) == 1:
        X = np.ascontiguousarray(feats, dtype=np.float32)  # what the forest validates to
        y = np.zeros(len(X))
        for tree in reg.estimators_:
            y += tree.predict(X, check_input=False)
        return y / len(reg.estimators_)
    if type(reg) is Ridge and np.ndim(reg.coef_) == 1:
        return feats @ reg.coef_ + reg.intercept_
    return reg.predict(feats)


def fit_window_regressor(kind: str, win: Windows, dofs: list[str], scaler: Scaler, target: str,
                         settings, history: int, seed: int) -> WindowRegressor:
    """``settings``: the kind's typed settings (``auvid.models.settings``: RidgeSettings,
    SVRSettings, RFSettings)."""
    from sklearn.ensemble import RandomForestRegressor
    from sklearn.linear_model import Ridge
    from sklearn.svm import SVR

    feats = window_features(scaler.x(win.x), history)
    y = (target_of(win, target) - scaler.y_mean) / scaler.y_std
    regs = {}
    rng = np.random.default_rng(seed)
    for i, d in enumerate(dofs):
        if kind == "arx":
            reg = Ridge(alpha=settings.alpha)
            idx = slice(None)
        elif kind == "svr":
            reg = SVR(C=settings.C, epsilon=settings.epsilon, gamma="scale")
            n = min(settings.max_samples, len(feats))
            idx = np.sort(rng.choice(len(feats), n, replace=False))
        elif kind == "rf":
            reg = RandomForestRegressor(n_estimators=settings.n_estimators,
                                        max_depth=settings.max_depth,
                                        min_samples_leaf=settings.min_samples_leaf,
                                        max_samples=settings.max_samples,
                                        random_state=seed, n_jobs=1)
            idx = slice(None)
        else:
            raise ValueError(f"unknown window regressor {kind!r} (arx, svr, rf)")
        reg.fit(feats[idx], y[idx, i])
        regs[d] = reg
    return WindowRegressor(kind, regs, dofs, scaler, target, history)


# ---- mechanistic (least-squares Fossen model) ------------------------------------------------

@dataclass
class MechanisticModel:
    """nu_{k+1} = nu_k + h M^-1 (Phi theta + b - C_RB nu - g(eta))   # Eq. 5-6 (discrete)."""

    M: np.ndarray  # (6, 6) rigid-body + added mass
    M_RB: np.ndarray
    restoring_args: tuple  # (W, B, r_g, r_b)
    A: np.ndarray  # (6, K) fitted coefficient matrix (only each term's own DOF row is free)
    bias: np.ndarray  # (6,) propulsion force/torque at the trim speed
    thrust_u: float  # dX/du of the propulsion (thrust falls with advance speed)
    dt: float
    dofs: list[str]
    name: str = "mechanistic"

    def __post_init__(self):
        self.M_inv = np.linalg.inv(self.M)

    def nu_dot(self, nu: np.ndarray, eta: np.ndarray, delta: np.ndarray) -> np.ndarray:
        from auvid.vehicle.model import coriolis, regressors, restoring

        tau = regressors(nu, delta) @ self.A.T + self.bias
        tau[..., 0] += self.thrust_u * nu[..., 0]
        return (tau - coriolis(self.M_RB, nu) - restoring(eta, *self.restoring_args)) @ self.M_inv.T

    def predict(self, x, state, rudders) -> np.ndarray:
        nu, eta = state[:, :6], state[:, 6:]
        nxt = nu + self.dt * self.nu_dot(nu, eta, rudders)
        return nxt[:, [DOF_INDEX[d] for d in self.dofs]]

    def to_dict(self, term_names) -> dict:
        coeffs = {name: float(self.A[dof, k]) for k, (name, dof) in
                  enumerate(term_names)}
        return {"coefficients": coeffs, "bias": self.bias.tolist(), "thrust_u": self.thrust_u,
                "M": self.M.tolist(), "M_RB": self.M_RB.tolist(),
                "restoring_args": [self.restoring_args[0], self.restoring_args[1],
                                   list(self.restoring_args[2]), list(self.restoring_args[3])],
                "dt": self.dt, "dofs": self.dofs}

    @classmethod
    def from_dict(cls, d: dict) -> MechanisticModel:
        from auvid.vehicle.model import TERMS, coefficient_matrix

        A = coefficient_matrix(d["coefficients"])
        assert A.shape[1] == len(TERMS)
        r = d["restoring_args"]
        return cls(M=np.asarray(d["M"]), M_RB=np.asarray(d["M_RB"]),
                   restoring_args=(r[0], r[1], tuple(r[2]), tuple(r[3])), A=A,
                   bias=np.asarray(d["bias"]), thrust_u=float(d["thrust_u"]), dt=float(d["dt"]),
                   dofs=list(d["dofs"]))


def fit_mechanistic(states: np.ndarray, next_states: np.ndarray, rudders: np.ndarray, params,
                    dt: float, dofs: list[str], alpha: float = 1e-6) -> MechanisticModel:
    """Least squares of Eq. 6 for the coefficients: per DOF i,
    [M (nu_{k+1} - nu_k)/h + C_RB(nu) nu + g(eta)]_i = Phi_i(nu, delta) theta_i + b_i (+ X_u u).

    ``states``/``next_states`` (N, 12), ``rudders`` (N, 2); ``params`` a ``VehicleParams``.
    """
    from auvid.vehicle.model import TERM_DOF, TERMS, coriolis, regressors, restoring

    M_RB = params.rigid_body_mass_matrix()
    M = M_RB + params.added_mass_matrix()
    rargs = (params.weight_N, params.buoyancy, tuple(params.r_g_m), tuple(params.r_b_m))
    nu, eta = states[:, :6], states[:, 6:]
    acc = (next_states[:, :6] - nu) / dt
    lhs = acc @ M.T + coriolis(M_RB, nu) + restoring(eta, *rargs)
    phi = regressors(nu, rudders)
    A = np.zeros((6, len(TERMS)))
    bias = np.zeros(6)
    thrust_u = 0.0
    for dof in range(6):
        cols = np.flatnonzero(TERM_DOF == dof)
        extra = [np.ones(len(nu))] + ([nu[:, 0]] if dof == 0 else [])
        X = np.column_stack([phi[:, cols]] + extra)
        scale = np.where(X.std(0) > 1e-12, X.std(0), 1.0)
        scale[len(cols)] = 1.0  # the bias column is constant
        Xs = X / scale
        # ridge: a direction the data never excite (e.g. roll terms in planar tests) stays at 0
        sol = np.linalg.solve(Xs.T @ Xs + alpha * len(Xs) * np.eye(Xs.shape[1]), Xs.T @ lhs[:, dof])
        sol = sol / scale
        A[dof, cols] = sol[:len(cols)]
        bias[dof] = sol[len(cols)]
        if dof == 0:
            thrust_u = float(sol[len(cols) + 1])
    return MechanisticModel(M=M, M_RB=M_RB, restoring_args=rargs, A=A, bias=bias,
                            thrust_u=thrust_u, dt=dt, dofs=list(dofs))


def save_mechanistic(model: MechanisticModel, path: Path) -> None:
    from auvid.vehicle.model import TERMS

    Path(path).write_text(json.dumps(model.to_dict([(t[0], t[1]) for t in TERMS]), indent=2))


def load_mechanistic(path: Path) -> MechanisticModel:
    return MechanisticModel.from_dict(json.loads(Path(path).read_text()))
