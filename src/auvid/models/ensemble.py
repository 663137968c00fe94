"""The identified model as a simulator: one-step models of the DOFs + the kinematics = a ``Plant``.

``models/`` layout (written by ``auvid train``, read without MLflow)::

    models/manifest.json            inputs, window, target, dt, dofs, seeds, methods, datasets
    models/<dtcn method>/s<seed>/<dof>/weights.pt + model.json
    models/<arx|svr|rf>/s<seed>/<dof>.joblib
    models/mechanistic/coefficients.json
    models/hybrid/backbone.json, models/hybrid/s<seed>/<dof>/weights.pt + model.json
    models/sindy/s<seed>/model.json, models/subnet/s<seed>/model.pt

(see ``auvid.models.identify``). ``load_ensemble(models_dir, method, seed=...)`` gives an
``EnsemblePlant``: it keeps its own window of past
inputs, predicts the next body velocities nu_{k+1} with the chosen method and integrates attitude
and position with the kinematics (trapezoidal rule on eta_dot = J(eta) nu + [V_c; 0]). Any subset
of the six DOFs: the others keep their initial values and only the coordinates the modelled DOFs
drive are integrated (``auvid.data.schema.integrated_eta``: x, y, psi and phi for a surge-sway-yaw-
roll ship; all twelve for the 6-DOF AUV). Batched:
``reset`` and ``step`` accept ``(12,)``/``(2,)`` or ``(B, 12)``/``(B, 2)``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from auvid.data.schema import OPTIONAL_COLUMNS, RUDDERS, STATE, integrated_eta
from auvid.models.features import Envelope, Scaler
from auvid.models.store import load_dtcn  # noqa: F401 (re-exported: the loader of a DTCN folder)
from auvid.vehicle.plant import PlantDiverged

MANIFEST = "manifest.json"
DTCN_METHODS = ("dtcn", "dbo-dtcn")
WINDOW_METHODS = ("arx", "svr", "rf")
PEER_METHODS = ("hybrid", "sindy", "subnet")
METHODS = DTCN_METHODS + WINDOW_METHODS + PEER_METHODS + ("mechanistic", "persistence")


def read_manifest(models_dir: Path) -> dict:
    path = Path(models_dir) / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: no trained models in {models_dir} "
                                "(run `auvid train` first)")
    return json.loads(path.read_text())


def method_seeds(meta: dict, method: str) -> list[int | None]:
    """The seeds a method was trained on ([None] for seedless methods: mechanistic, persistence)."""
    seeds = meta["methods"][method].get("seeds")
    return [None] if not seeds else [int(s) for s in seeds]


def scaling_of(meta: dict, method: str) -> tuple[Scaler, Envelope]:
    d = meta.get("datasets", {}).get(meta["methods"][method].get("data", "plain"))
    if d is None:
        return Scaler.from_dict(meta["scaler"]), Envelope.from_dict(meta["envelope"])
    return Scaler.from_dict(d["scaler"]), Envelope.from_dict(d["envelope"])


def load_predictor(models_dir: Path, method: str, seed: int | None = None):
    """The one-step predictor of ``method`` trained with ``seed`` (default: the first seed; see
    ``auvid.models.baselines``), and the manifest."""
    from auvid.models import baselines

    models_dir = Path(models_dir)
    meta = read_manifest(models_dir)
    if method not in METHODS and method.removesuffix("+mirror") not in DTCN_METHODS:
        raise ValueError(f"unknown method {method!r}; known: {list(METHODS)}")
    if method not in meta["methods"]:
        hint = (" (DBO-DTCN needs tuned hyperparameters: run `auvid tune` then `auvid train`)"
                if method.startswith("dbo-dtcn") else "")
        raise FileNotFoundError(f"{models_dir / method}: method {method!r} was not trained "
                                f"(trained: {sorted(meta['methods'])}){hint}")
    seeds = method_seeds(meta, method)
    if seed is None or seeds == [None]:
        seed = seeds[0]
    elif int(seed) not in seeds:
        raise FileNotFoundError(f"{models_dir / method}: no models for seed {seed} "
                                f"(trained seeds: {seeds})")
    dofs, target = meta["dofs"], meta["target"]
    scaler, envelope = scaling_of(meta, method)
    folder = models_dir / method / f"s{seed}"
    if method == "persistence":
        return baselines.Persistence(dofs), meta
    info = meta["methods"][method]
    if info["kind"] == "dtcn":
        models = [load_dtcn(folder / d)[0] for d in dofs]
        return baselines.DTCNPredictor(method, models, dofs, scaler, target), meta
    if info["kind"] == "hybrid":
        from auvid.models.hybrid import HybridPredictor
        from auvid.models.maneuvering import load_maneuvering

        residual = baselines.DTCNPredictor(method, [load_dtcn(folder / d)[0] for d in dofs], dofs,
                                           scaler, "next")
        off = set(info.get("backbone_only", {}).get(str(seed), []))
        return HybridPredictor(load_maneuvering(models_dir / info["backbone"]), residual,
                               envelope, np.asarray(info["residual_bound"]),
                               list(dofs), np.array([d not in off for d in dofs])), meta
    if info["kind"] in ("sindy", "subnet"):
        from auvid.models import peers

        path = folder / info["file"]
        if not path.is_file():
            raise FileNotFoundError(f"{path} not found (re-run `auvid train`)")
        load = peers.load_sindy if info["kind"] == "sindy" else peers.load_subnet
        return load(path), meta
    if method in WINDOW_METHODS:
        import joblib

        regs = {}
        for d in dofs:
            path = folder / f"{d}.joblib"
            if not path.is_file():
                raise FileNotFoundError(f"{path} not found (re-run `auvid train`)")
            regs[d] = joblib.load(path)
        return baselines.WindowRegressor(method, regs, dofs, scaler, target,
                                         meta["methods"][method].get("history", 1)), meta
    path = models_dir / "mechanistic" / "coefficients.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found (re-run `auvid train`)")
    if meta["methods"][method].get("family") == "maneuvering":
        from auvid.models.maneuvering import load_maneuvering

        return load_maneuvering(path), meta
    return baselines.load_mechanistic(path), meta


class EnsemblePlant:
    """A ``Plant`` made of one-step models: reset(state12, rudders), step(rudders) -> state12.

    The actuators it is driven by are ``actuators``: the rudders, and the propeller speed n where
    the models take it as an input. ``rudders`` arguments are (B, 2) rudders or (B, A) actuators;
    given rudders only, a model that takes n keeps the last n it was given (``reset`` needs it,
    or a speed to hold: ``hold(n=...)``, as path following gives it).
    """

    def __init__(self, predictor, inputs: list[str], window: int, dt: float, envelope: Envelope,
                 dofs: list[str], method: str = "model", saturate_rudders: bool = True):
        unknown = [d for d in dofs if d not in STATE[:6]]
        if not dofs or unknown:
            raise ValueError(f"EnsemblePlant: dofs {list(dofs)} must be a non-empty subset of "
                             f"{list(STATE[:6])}")
        self.predictor, self.inputs, self.window, self.dt = predictor, list(inputs), int(window), dt
        self.envelope, self.dofs, self.method = envelope, list(dofs), method
        self.saturate_rudders = bool(saturate_rudders)
        self.current_ned = np.zeros(3)
        self.actuators = RUDDERS + tuple(a for a in OPTIONAL_COLUMNS if a in self.inputs)
        self._cols = []  # (source, index) of each input: 0 = state, 1 = actuators
        for c in self.inputs:
            self._cols.append((0, STATE.index(c)) if c in STATE else (1, self.actuators.index(c)))
        self._rudder_cols = [i for i, (src, _) in enumerate(self._cols) if src == 1]
        self._check_cols = [i for i, (src, _) in enumerate(self._cols) if src == 0]
        # column of each input in [state (12) | actuators (A)]: one fancy-index per step
        self._feature_index = np.array([j if src == 0 else 12 + j for src, j in self._cols])
        self._check_low = np.asarray(envelope.low, dtype=float)[self._check_cols]
        self._check_high = np.asarray(envelope.high, dtype=float)[self._check_cols]
        # the modelled DOFs' columns of the state; the others keep their initial values, and the
        # kinematics integrate only the coordinates they drive (``integrated_eta``)
        self._nu_index = [STATE.index(d) for d in self.dofs]
        self._eta_mask = integrated_eta(self.dofs)
        self._min_speed = getattr(predictor, "min_speed_mps", None)
        lo = dict(zip(envelope.names, np.asarray(envelope.lo_data), strict=False))
        hi = dict(zip(envelope.names, np.asarray(envelope.hi_data), strict=False))
        # Actuators beyond the trained range are recorded (``actuator_excess``) so that callers
        # can flag them; with ``saturate_rudders`` they are also saturated there (a controller's
        # plant), else given to the model as they are (a validation test sailed as logged).
        self.actuator_low = np.array([lo.get(r, -np.inf) for r in self.actuators])
        self.actuator_high = np.array([hi.get(r, np.inf) for r in self.actuators])
        # per batch row and actuator: largest |actuator - range| (rad; rps for n)
        self.actuator_excess = np.zeros((0, len(self.actuators)))
        self._held = None  # the last actuators given (a model with n keeps its n)
        self._hold = None  # (A,) actuators a reset with rudders only starts from (``hold``)
        self._state = None
        self._past = None
        self.steps = 0
        self.diverged_rows: list[int] = []  # batch rows that left the envelope (last raise)

    @property
    def rudder_excess(self) -> np.ndarray:
        """(B, 2): the rudders' part of ``actuator_excess`` [rad]."""
        return self.actuator_excess[:, :len(RUDDERS)]

    def hold(self, **values: float) -> None:
        """Hold the actuators other than the rudders at ``values`` (``n=...``: the propeller speed
        [rps]) from every ``reset`` given rudders only; a controller that commands the rudders
        alone (path following) sails a model that takes n this way."""
        extra = self.actuators[len(RUDDERS):]
        unknown = sorted(set(values) - set(extra))
        missing = [a for a in extra if a not in values]
        if unknown or missing:
            raise ValueError(f"{self.method} plant: hold takes {list(extra)}, got {sorted(values)}")
        self._hold = np.array([0.0] * len(RUDDERS) + [float(values[a]) for a in extra])[None]

    def features(self, state: np.ndarray, rudders: np.ndarray) -> np.ndarray:
        return np.concatenate([state, rudders], axis=-1)[..., self._feature_index]

    def _actuators(self, given, B: int, held=None) -> np.ndarray:
        """(B, A) actuators from ``given`` (rudders (B, 2) or actuators (B, A)); rudders only
        complete with ``held``'s other actuators (the propeller speed a model with n keeps)."""
        A = len(self.actuators)
        a = np.atleast_2d(np.asarray(given, dtype=float))
        if a.shape[-1] == A:
            return np.broadcast_to(a, (B, A)).copy()
        if a.shape[-1] != len(RUDDERS):
            raise ValueError(f"{self.method} plant: actuators must be {list(RUDDERS)} or "
                             f"{list(self.actuators)}, got {a.shape[-1]} columns")
        if held is None:
            raise ValueError(f"{self.method} plant: its models take {list(self.actuators)} as "
                             f"inputs; give reset the {list(self.actuators[len(RUDDERS):])} too "
                             "(or hold them: plant.hold)")
        return np.concatenate([np.broadcast_to(a, (B, len(RUDDERS))),
                               np.broadcast_to(held[:, len(RUDDERS):], (B, A - len(RUDDERS)))],
                              axis=1)

    def reset(self, state: np.ndarray, rudders: np.ndarray | None = None,
              history: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Start from ``state``; the window's past is ``history`` = (states (B, W-1, 12), rudders
        (B, W-1, 2)) when given, else the initial state and rudders held (a steady start)."""
        state = np.asarray(state, dtype=float)
        self._single = state.ndim == 1
        state = np.atleast_2d(state).copy()
        if state.shape[1] != 12:
            raise ValueError(f"reset: state must have 12 entries {list(STATE)}, got {state.shape}")
        B, A = state.shape[0], len(self.actuators)
        rudders = self._actuators(np.zeros(len(RUDDERS)) if rudders is None else rudders, B,
                                  self._hold)
        if history is None:
            f0 = self.features(state, self._clip(rudders))
            self._past = np.repeat(f0[:, None], self.window - 1, axis=1)
        else:
            hs, hr = (np.asarray(a, dtype=float) for a in history)
            hs, hr = hs.reshape(B, -1, 12), hr.reshape(B, -1, hr.shape[-1])
            if hs.shape[1] != self.window - 1:
                raise ValueError(f"reset: history must hold window-1 = {self.window - 1} samples")
            if self.window > 1:
                hr = np.stack([self._actuators(hr[:, t], B, rudders) for t in range(hr.shape[1])],
                              axis=1)
            self._past = np.stack([self.features(hs[:, t], hr[:, t])
                                   for t in range(self.window - 1)], axis=1) \
                if self.window > 1 else np.zeros((B, 0, len(self._cols)))
        self._state = state
        self.steps = 0
        self.actuator_excess = np.zeros((B, A))
        self._held = rudders
        self._clip(rudders)
        self._check(state, rudders)

    def _clip(self, rudders: np.ndarray) -> np.ndarray:
        """The rudders the model is given (saturated or not), their excess recorded."""
        clipped = np.clip(rudders, self.actuator_low, self.actuator_high)
        excess = np.abs(rudders - clipped)
        if self.actuator_excess.shape == excess.shape:
            np.maximum(self.actuator_excess, excess, out=self.actuator_excess)
        else:
            self.actuator_excess = excess.copy()
        return clipped if self.saturate_rudders else np.asarray(rudders, dtype=float)

    def _check(self, state, rudders, features=None) -> None:
        """Raise ``PlantDiverged`` on a NaN state or one outside the envelope (``features``: the
        inputs of ``state`` and the clipped ``rudders`` when already computed)."""
        if not np.isfinite(state).all():
            b = int(np.argwhere(~np.isfinite(state))[0, 0])
            self.diverged_rows = sorted({int(i) for i in np.argwhere(~np.isfinite(state))[:, 0]})
            raise PlantDiverged(f"{self._name(b)} ensemble: state is NaN/inf at step {self.steps} "
                                f"(batch {b}): {state[b]}")
        f = (self.features(state, self._clip(rudders)) if features is None
             else features)[:, self._check_cols]
        lo, hi = self._check_low, self._check_high
        bad = (f < lo) | (f > hi)
        if bad.any():
            names = [self.inputs[i] for i in self._check_cols]
            b, c = (int(v) for v in np.argwhere(bad)[0])
            self.diverged_rows = sorted({int(i) for i in np.flatnonzero(bad.any(axis=1))})
            raise PlantDiverged(
                f"{self._name(b)} ensemble left its training envelope at step {self.steps} "
                f"(batch {b}): {names[c]} = {f[b, c]:.4g} outside [{lo[c]:.4g}, {hi[c]:.4g}] "
                f"(training range +- {self.envelope.margin:.0%} of the range)")

    def _name(self, row: int) -> str:
        """The model that simulates batch ``row`` (a grouped predictor's member ensemble)."""
        member = getattr(self.predictor, "member_of", None)
        return member(row) if callable(member) else self.method

    def _check_speed(self, state) -> None:
        """Raise ``PlantDiverged`` where a model defined in the prime system (a ship's manoeuvring
        model) would divide by a speed below its ``min_speed_mps``."""
        if self._min_speed is None:
            return
        slow = ~(np.hypot(state[:, 0], state[:, 1]) >= self._min_speed)
        if slow.any():
            self.diverged_rows = [int(i) for i in np.flatnonzero(slow)]
            b = self.diverged_rows[0]
            raise PlantDiverged(f"{self._name(b)}: speed {np.hypot(*state[b, :2]):.3g} m/s at step "
                                f"{self.steps} (batch {b}) is below the model's min_speed_mps "
                                f"{self._min_speed:g}")

    def step(self, rudders: np.ndarray) -> np.ndarray:
        from auvid.vehicle.kinematics import eta_dot

        if self._state is None:
            raise RuntimeError("EnsemblePlant.step before reset")
        state = self._state
        B = state.shape[0]
        given = self._actuators(rudders, B, self._held)
        rud = self._clip(given)
        f_now = self.features(state, rud)
        self._check(state, rud, f_now)
        self._check_speed(state)
        x = np.concatenate([self._past, f_now[:, None]], axis=1)
        nu, eta = state[:, :6], state[:, 6:]
        nu_next = nu.copy()
        nu_next[:, self._nu_index] = self.predictor.predict(x, state, rud[:, :len(RUDDERS)])
        e0 = eta_dot(eta, nu, self.current_ned)
        e1 = eta_dot(eta + self.dt * e0, nu_next, self.current_ned)
        eta_next = np.where(self._eta_mask, eta + 0.5 * self.dt * (e0 + e1), eta)
        new = np.concatenate([nu_next, eta_next], axis=1)
        if not np.all(np.isfinite(new)):
            self._check(new, rud)  # raises before the step is committed: callers may retry
        self._past = x[:, 1:]
        self._state = new
        self._held = given
        self.steps += 1
        return new[0].copy() if self._single else new.copy()

    def keep(self, rows) -> None:
        """Go on with only these batch rows (e.g. after some of them diverged)."""
        rows = list(rows)
        self._state, self._past = self._state[rows], self._past[rows]
        self.actuator_excess = self.actuator_excess[rows]
        if self._held is not None:
            self._held = self._held[rows]
        if np.ndim(self.current_ned) == 2:  # one current per row
            self.current_ned = self.current_ned[rows]
        if hasattr(self.predictor, "keep_rows"):
            self.predictor.keep_rows(rows)

    def select_rows(self, rows) -> None:
        """The next ``reset`` steps only these rows of the full batch (a grouped predictor keeps
        track of which ensemble each row belongs to); a plain ensemble ignores it."""
        if hasattr(self.predictor, "select_rows"):
            self.predictor.select_rows(rows)

    @property
    def state(self) -> np.ndarray:
        return self._state[0].copy() if self._single else self._state.copy()


class GroupedDTCNPredictor:
    """Several trained DTCN ensembles (same inputs, window, DOFs and scaling) as stacked
    networks: row b of a batch is simulated by ensemble ``groups[b]``. The ensembles of one method
    share a ``StackedDTCN`` (one per method: a stack pads every GRU to its largest hidden size, and
    a tuned method's sizes differ from the untuned one's); each model reads only its ensemble's
    rows (per-model inputs), so K ensembles of B rows cost about one ensemble of K*B rows in
    operator calls. ``set_groups`` gives the full batch's groups, ``select_rows`` / ``keep_rows``
    follow a plant that steps a subset of them. ``labels`` name the ensembles in messages
    (default: their method names)."""

    def __init__(self, predictors: list, labels: list[str] | None = None):
        from auvid.models.stack import StackedDTCN

        first = predictors[0]
        for p in predictors[1:]:
            if p.dofs != first.dofs or p.target != first.target or \
                    not np.allclose(p.scaler.x_mean, first.scaler.x_mean) or \
                    not np.allclose(p.scaler.y_std, first.scaler.y_std):
                raise ValueError("grouped ensembles must share DOFs, target and scaling "
                                 "(models trained on the same dataset)")
        self.names = [p.name for p in predictors]
        self.name, self.dofs, self.scaler, self.target = "grouped", first.dofs, first.scaler, first.target
        self.K, self.D = len(predictors), len(first.dofs)
        self.labels = list(self.names) if labels is None else list(labels)
        if len(self.labels) != self.K:
            raise ValueError(f"grouped predictor: {len(self.labels)} labels for {self.K} ensembles")
        # (ensemble indices, their stacked network) per method, in order of first appearance
        self.stacks = []
        for name in dict.fromkeys(self.names):
            members = [k for k, n in enumerate(self.names) if n == name]
            net = StackedDTCN([m for k in members for m in predictors[k].models]).eval()
            self.stacks.append((members, net))
        self._y_std, self._y_mean = first._y_std, first._y_mean
        self._all = np.zeros(0, int)
        self._set(np.zeros(0, int))

    def _set(self, groups: np.ndarray) -> None:
        """The rows' groups, and per stack the rows of each member ensemble (padded to the largest
        count with its first row) as a (members, P) table, or None when none of its rows sails."""
        self.groups = groups
        self._tables = []
        for members, _ in self.stacks:
            rows = [np.flatnonzero(groups == k) for k in members]
            P = max(len(r) for r in rows)
            table = None if P == 0 else \
                np.stack([np.r_[r, np.full(P - len(r), r[0] if len(r) else 0)] for r in rows])
            self._tables.append((rows, table))

    def set_groups(self, groups) -> None:
        self._all = np.asarray(groups, int)
        self._set(self._all.copy())

    def select_rows(self, rows) -> None:
        self._set(self._all[np.asarray(rows, int)])

    def keep_rows(self, rows) -> None:
        self._set(self.groups[np.asarray(rows, int)])

    def member_of(self, row: int) -> str:
        """The ensemble (``labels``, e.g. ``dbo-dtcn/s2``) that simulates batch ``row``."""
        return self.labels[int(self.groups[row])]

    def predict(self, x, state, rudders) -> np.ndarray:
        import torch

        from auvid.models.baselines import to_next

        B = len(x)
        if len(self.groups) != B:
            raise ValueError(f"grouped predictor: {B} rows but {len(self.groups)} row groups")
        xs = self.scaler.x(x)
        out = np.empty((B, self.D))
        for (members, net), (rows, table) in zip(self.stacks, self._tables, strict=True):
            if table is None:  # no row of these ensembles is sailing
                continue
            P = table.shape[1]
            xp = np.repeat(xs[table].transpose(1, 0, 2, 3), self.D, axis=1)  # (P, K*D, W, F)
            with torch.no_grad():
                y = net(torch.from_numpy(np.ascontiguousarray(xp))).numpy()
            y = y.reshape(P, len(members), self.D)
            for j, r in enumerate(rows):
                out[r] = y[:len(r), j]
        return to_next(out * self._y_std + self._y_mean, state, self.dofs, self.target)


def load_ensembles(models_dir, members: list[tuple[str, int | None]]) -> EnsemblePlant:
    """Several trained DTCN ensembles ``[(method, seed), ...]`` of ``models_dir`` as one batched
    plant over a :class:`GroupedDTCNPredictor`; call ``plant.predictor.set_groups`` with each
    row's member index before ``reset``."""
    models_dir = Path(models_dir)
    preds, meta = [], None
    for method, seed in members:
        pred, meta = load_predictor(models_dir, method, seed)
        if not hasattr(pred, "models"):
            raise ValueError(f"load_ensembles: {method} is not a DTCN method")
        preds.append(pred)
    _, envelope = scaling_of(meta, members[0][0])
    grouped = GroupedDTCNPredictor(preds, [f"{m}/s{s}" for m, s in members])
    return EnsemblePlant(grouped, meta["inputs"], meta["window"], meta["dt"], envelope,
                         meta["dofs"], "+".join(grouped.labels))


def load_ensemble(models_dir, method: str = "dbo-dtcn", dt: float | None = None,
                  seed: int | None = None) -> EnsemblePlant:
    """The trained ``method`` (of ``seed``) of ``models_dir`` as a batched ``Plant`` (no MLflow)."""
    predictor, meta = load_predictor(Path(models_dir), method, seed)
    if dt is not None and abs(float(dt) - meta["dt"]) > 1e-9:
        raise ValueError(f"load_ensemble: dt={dt} but the models in {models_dir} are discrete-time "
                         f"models at dt={meta['dt']} s (the data step); step the plant at that rate")
    _, envelope = scaling_of(meta, method)
    return EnsemblePlant(predictor, meta["inputs"], meta["window"], meta["dt"], envelope,
                         meta["dofs"], method)
