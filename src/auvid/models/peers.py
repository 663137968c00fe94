"""Peer methods from the system-identification literature, as the libraries ship them (issue 30).

Both implement the one-step predictor interface of ``auvid.models.baselines``
(``predict(x, state, rudders) -> (B, D)`` next values of the modelled DOFs ``dofs``), are fitted on
the same ``TrainingData`` as every other method (the fit samples / rows before each training
test's early-stopping cut) and run free in ``auvid.models.ensemble.EnsemblePlant`` unchanged.

Variables (both peers): the *state* is the modelled DOFs; the *controls* are the other columns of
``model.inputs`` (the attitude angles phi/theta of the restoring terms and the rudders, for six
DOFs ``[phi, theta, delta1, delta2]``), taken at step k from ``state``/``rudders``. The controls are
fed, not predicted: in a free run the plant integrates the attitude itself.

* ``sindy`` - PySINDy (``pysindy``): sparse regression (STLSQ, ridge) on a polynomial library of
  the state and controls. ``SindySettings.discrete_time`` (default): ``pysindy.DiscreteSINDy``
  fitted to the increment nu_{k+1} - nu_k (its ``x_next`` argument), so nu_{k+1} = nu_k +
  Theta(nu_k, c_k) Xi; else ``pysindy.SINDy`` fitted to pysindy's own derivative estimate
  (``SmoothedFiniteDifference`` of each training test) and stepped by forward Euler,
  nu_{k+1} = nu_k + dt Theta(nu_k, c_k) Xi. Variables and targets are divided by their RMS over the fit samples
  (not centred: a monomial of the scaled variables is the same monomial of the physical ones, so
  the sparsity pattern and the equations carry over exactly), which makes one STLSQ threshold
  meaningful for every DOF and term. ``SindyPredictor.predict`` evaluates the library as a
  gather-and-product of the fitted combinations and one matrix product (the same arithmetic as
  pysindy's ``predict``, which costs ~100x more per free-run step in its input validation);
  ``predict_library`` goes through pysindy itself (kept on the fitted object, not serialised).
* ``subnet`` - deepSI's SUBNET (``deepSI.SUBNET``): an encoder state-space model, encoder
  x_{k+1} = psi(u_{k-n+1..k}, y_{k-n+1..k}) from the past window, x_{k+1} = f(x_k, u_k),
  y_k = h(x_k), residual MLPs, trained with ``deepSI.fit`` on its own truncated simulation loss
  (``T``-step rollouts from encoded states) with early stopping on the simulation of the
  early-stopping tails. y = the modelled DOFs, u = the controls. See ``SubnetPredictor`` for how the
  one-step interface keeps the latent state across free-run steps.
"""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from auvid.data.schema import OPTIONAL_COLUMNS, RUDDERS, STATE
from auvid.models.features import SampleError, early_stopping_cut, target_of
from auvid.settings import Count, NonNegativeFloat, PositiveFloat, settings

SOURCE = list(STATE) + list(RUDDERS)  # the columns of [state (12) | rudders (2)]


def split_variables(dofs: list[str], inputs: list[str]) -> tuple[list[str], list[str]]:
    """(state, controls): the modelled DOFs and the other input columns (angles, rudders, the
    propeller speed)."""
    controls = [c for c in inputs if c not in dofs]
    bad = [c for c in [*dofs, *controls] if c not in SOURCE and c not in OPTIONAL_COLUMNS]
    if bad:
        raise SampleError(f"peer models: columns {bad} are not state/actuator columns "
                          f"{SOURCE + list(OPTIONAL_COLUMNS)}")
    return list(dofs), controls


def _source(state: np.ndarray, rudders: np.ndarray, index: np.ndarray) -> np.ndarray:
    return np.concatenate([np.asarray(state, dtype=np.float64),
                           np.asarray(rudders, dtype=np.float64)], axis=1)[:, index]


def _variables(x, state, rudders, names: list[str], inputs: list[str]) -> np.ndarray:
    """(N, len(names)) the variables at step k: the state's and rudders' columns, and the other
    actuators (the propeller speed) from the window's last step."""
    out = np.empty((len(state), len(names)))
    own = [i for i, c in enumerate(names) if c in SOURCE]
    out[:, own] = _source(state, rudders, np.array([SOURCE.index(names[i]) for i in own],
                                                   dtype=np.intp))
    for i, c in enumerate(names):
        if c not in SOURCE:
            out[:, i] = np.asarray(x, dtype=np.float64)[:, -1, inputs.index(c)]
    return out


def _rms(a: np.ndarray) -> np.ndarray:
    r = np.sqrt(np.mean(np.square(a), axis=0))
    return np.where(r > 1e-12, r, 1.0)  # a column that never moves (roll in planar tests)


# ---- SINDy -----------------------------------------------------------------------------------

@settings(key="train.sindy")
class SindySettings:
    """How ``fit_sindy`` fits PySINDy (``conf/train/default.yaml`` ``sindy``).

    ``threshold``: STLSQ's threshold on the coefficients of the RMS-scaled model (a term whose
    scaled coefficient falls below it is dropped; the scaled targets and library terms are O(1)).
    ``alpha``: ridge weight per fit sample (pysindy's ``alpha`` is ``alpha x samples``, so the
    regularisation does not depend on ``max_samples``). ``max_samples``: at most this many fit
    samples, a seeded random subset (``None``: all). ``unbias``: STLSQ's unregularised refit on the
    selected terms (off: the 1, u, u^2 columns are nearly collinear at a steady speed, and the
    ridge keeps their coefficients bounded).
    """

    degree: Count
    threshold: NonNegativeFloat
    alpha: NonNegativeFloat
    max_iter: Count
    max_samples: Count | None
    discrete_time: bool
    unbias: bool


class SindyPredictor:
    """A fitted SINDy model as a one-step predictor (see the module docstring).

    ``combos`` (K, degree): the variable indices of each library term, padded with the index of a
    constant 1 (``len(names)``); ``coef`` (D, K) the scaled model's coefficients (pysindy's
    ``coefficients()``); ``scale_in`` (n,) / ``scale_out`` (D,) the RMS scales.
    """

    name = "sindy"

    def __init__(self, dofs: list[str], controls: list[str], terms: list[str], combos: np.ndarray,
                 coef: np.ndarray, scale_in: np.ndarray, scale_out: np.ndarray,
                 discrete_time: bool, dt: float, equations: list[str] | None = None,
                 equations_scaled: list[str] | None = None, settings: dict | None = None,
                 info: dict | None = None, sindy=None, window_columns: dict | None = None):
        self.dofs, self.controls = list(dofs), list(controls)
        # the window column of each variable that is not a state or rudder column (n)
        self.window_columns = {str(k): int(v) for k, v in (window_columns or {}).items()}
        self.names = self.dofs + self.controls
        self.terms = list(terms)
        self.combos = np.asarray(combos, dtype=np.intp)
        self.coef = np.asarray(coef, dtype=np.float64)
        self.scale_in = np.asarray(scale_in, dtype=np.float64)
        self.scale_out = np.asarray(scale_out, dtype=np.float64)
        self.discrete_time, self.dt = bool(discrete_time), float(dt)
        self.equations = list(equations or [])
        self.equations_scaled = list(equations_scaled or [])
        self.settings, self.info = dict(settings or {}), dict(info or {})
        self.sindy = sindy  # the fitted pysindy object (after fit_sindy; None once loaded)
        K, D, n = len(self.terms), len(self.dofs), len(self.names)
        if self.coef.shape != (D, K) or self.combos.shape[0] != K:
            raise ValueError(f"SINDy model: {D} DOFs x {K} terms, but coefficients "
                             f"{self.coef.shape} and combinations {self.combos.shape}")
        if self.combos.size and (self.combos.min() < 0 or self.combos.max() > n):
            raise ValueError(f"SINDy model: term combinations index past the {n} variables")
        # where each variable comes from: the state's or the rudders' columns, or the window's
        missing = [c for c in self.names if c not in SOURCE and c not in self.window_columns]
        if missing:
            raise ValueError(f"SINDy model: variables {missing} need their window_columns")
        src = [SOURCE.index(c) if c in SOURCE else -1 for c in self.names]
        self._from_state = np.array([i for i, j in enumerate(src) if 0 <= j < 12], dtype=np.intp)
        self._state_cols = np.array([j for j in src if 0 <= j < 12], dtype=np.intp)
        self._from_rudders = np.array([i for i, j in enumerate(src) if j >= 12], dtype=np.intp)
        self._rudder_cols = np.array([j - 12 for j in src if j >= 12], dtype=np.intp)
        self._from_window = np.array([i for i, j in enumerate(src) if j < 0], dtype=np.intp)
        self._window_cols = np.array([self.window_columns[self.names[i]]
                                      for i in self._from_window], dtype=np.intp)
        self._scale_pad = np.append(self.scale_in, 1.0)  # the constant 1 stays 1
        self._nu = np.array([STATE.index(d) for d in self.dofs], dtype=np.intp)
        self._coef_t = np.ascontiguousarray(self.coef.T)
        self._gain = self.scale_out * (self.dt if not self.discrete_time else 1.0)

    # -- the library -----------------------------------------------------------------------
    def _padded(self, state: np.ndarray, rudders: np.ndarray, x=None) -> np.ndarray:
        """(B, n + 1) the RMS-scaled variables [dofs | controls] at step k and a constant 1."""
        z = np.empty((len(state), len(self.names) + 1))
        z[:, self._from_state] = state[:, self._state_cols]
        z[:, self._from_rudders] = np.asarray(rudders, dtype=np.float64)[:, self._rudder_cols]
        if self._from_window.size:  # the propeller speed, from the window's last step
            z[:, self._from_window] = np.asarray(x, dtype=np.float64)[:, -1, self._window_cols]
        z[:, -1] = 1.0
        z /= self._scale_pad
        return z

    def scaled(self, state: np.ndarray, rudders: np.ndarray, x=None) -> np.ndarray:
        """(B, n) the RMS-scaled variables [dofs | controls] at step k."""
        return self._padded(np.asarray(state, dtype=np.float64), rudders, x)[:, :-1]

    def library(self, z: np.ndarray) -> np.ndarray:
        """(B, K) the library terms of scaled variables ``z`` (B, n): each term the product of
        its variables (pysindy's ``PolynomialLibrary.transform`` arithmetic)."""
        zp = np.concatenate([z, np.ones((len(z), 1))], axis=1)
        return zp[:, self.combos].prod(-1)

    def rhs(self, z: np.ndarray) -> np.ndarray:
        """(B, D) the scaled model's right-hand side (increment or derivative, scaled)."""
        return self.library(z) @ self._coef_t

    def predict(self, x, state, rudders) -> np.ndarray:
        state = np.asarray(state, dtype=np.float64)
        theta = self._padded(state, rudders, x)[:, self.combos].prod(-1)
        return state[:, self._nu] + (theta @ self._coef_t) * self._gain

    def predict_library(self, x, state, rudders) -> np.ndarray:
        """``predict`` through pysindy's own ``predict`` (the fitted object only)."""
        if self.sindy is None:
            raise RuntimeError("predict_library needs the fitted pysindy model (fit_sindy); a "
                               "loaded model has only the coefficients")
        state = np.asarray(state, dtype=np.float64)
        z = self.scaled(state, rudders, x)
        D = len(self.dofs)
        if self.controls:
            out = self.sindy.predict(z[:, :D], u=z[:, D:])
        else:
            out = self.sindy.predict(z[:, :D])
        return state[:, self._nu] + np.asarray(out) * self._gain

    # -- coefficients in physical units ----------------------------------------------------
    def physical_coefficients(self) -> np.ndarray:
        """(D, K) the coefficients of the physical monomials: increment per step (discrete time)
        or derivative per second (continuous time) of each DOF."""
        s = np.concatenate([self.scale_in, [1.0]])
        return self.coef * self.scale_out[:, None] / s[self.combos].prod(-1)[None, :]

    def to_dict(self) -> dict:
        phys = self.physical_coefficients()
        return {
            "kind": "sindy", "format": 1, "dofs": self.dofs, "controls": self.controls,
            "discrete_time": self.discrete_time, "dt": self.dt,
            "target": "increment" if self.discrete_time else "derivative",
            "terms": self.terms, "combinations": self.combos.tolist(),
            "scale_in": self.scale_in.tolist(), "scale_out": self.scale_out.tolist(),
            "coefficients_scaled": self.coef.tolist(),
            "coefficients": {d: {t: float(c) for t, c in zip(self.terms, row, strict=True)
                                 if c != 0.0}
                             for d, row in zip(self.dofs, phys, strict=True)},
            "equations": self.equations, "equations_scaled": self.equations_scaled,
            "settings": self.settings, "info": self.info,
        } | ({"window_columns": self.window_columns} if self.window_columns else {})

    @classmethod
    def from_dict(cls, d: dict) -> SindyPredictor:
        if d.get("kind") != "sindy":
            raise ValueError(f"not a SINDy model (kind {d.get('kind')!r})")
        return cls(dofs=d["dofs"], controls=d["controls"], terms=d["terms"],
                   combos=np.asarray(d["combinations"], dtype=np.intp),
                   coef=np.asarray(d["coefficients_scaled"], dtype=np.float64).reshape(
                       len(d["dofs"]), len(d["terms"])),
                   scale_in=np.asarray(d["scale_in"]), scale_out=np.asarray(d["scale_out"]),
                   discrete_time=d["discrete_time"], dt=d["dt"], equations=d.get("equations"),
                   equations_scaled=d.get("equations_scaled"), settings=d.get("settings"),
                   info=d.get("info"), window_columns=d.get("window_columns"))


def _combinations(powers: np.ndarray, n: int) -> np.ndarray:
    """(K, max degree) variable indices of each term (with repetition, ascending), padded with
    ``n`` (the constant 1)."""
    deg = max(int(powers.sum(1).max()), 1)
    out = np.full((len(powers), deg), n, dtype=np.intp)
    for k, p in enumerate(powers):
        idx = np.repeat(np.arange(len(p)), p)
        out[k, :len(idx)] = idx
    return out


def _equation_strings(dofs, terms, coef, discrete_time: bool, precision: int = 6) -> list[str]:
    lhs = (lambda d: f"{d}[k+1] - {d}[k]") if discrete_time else (lambda d: f"d{d}/dt")
    out = []
    for d, row in zip(dofs, coef, strict=True):
        parts = [f"{c:+.{precision}g} {t}" if t != "1" else f"{c:+.{precision}g}"
                 for c, t in zip(row, terms, strict=True) if c != 0.0]
        out.append(f"{lhs(d)} = {' '.join(parts) if parts else '0'}")
    return out


def sindy_derivatives(data, dofs: list[str]) -> np.ndarray:
    """(N, D) pysindy's estimate of d nu / dt at each fit window's step k: its
    ``SmoothedFiniteDifference`` (Savitzky-Golay, 11 samples, cubic) over the rows before each
    training test's early-stopping cut."""
    import pysindy as ps

    from auvid.data.schema import column_array

    diff = ps.SmoothedFiniteDifference()
    per_test = []
    for frame in data.tables.values():
        cut = early_stopping_cut(len(frame), data.es_fraction)
        nu = np.stack([column_array(frame, d) for d in dofs], axis=1)[:cut]
        per_test.append(np.asarray(diff(nu, t=data.dt)))
    win = data.fit_windows
    return np.stack([per_test[i][k] for i, k in zip(win.test, win.k, strict=True)])


def fit_sindy(data, settings: SindySettings, seed: int | None = None
              ) -> SindyPredictor:
    """Fit PySINDy with control inputs to the fit samples of ``data`` (``TrainingData``); see the
    module docstring. ``seed`` draws the ``max_samples`` subset (``None``: evenly spaced)."""
    import pysindy as ps

    dofs, controls = split_variables(data.dofs, data.inputs)
    names = dofs + controls
    win = data.fit_windows
    v = _variables(win.x, win.state, win.rudders, names, data.inputs)
    if settings.discrete_time:
        target = target_of(win, "increment")  # nu_{k+1} - nu_k (model.target_smoothing applies)
    else:
        target = sindy_derivatives(data, dofs)
    n_all = len(v)
    if settings.max_samples is not None and n_all > settings.max_samples:
        if seed is None:
            keep = np.linspace(0, n_all - 1, settings.max_samples).round().astype(int)
        else:
            keep = np.sort(np.random.default_rng(seed).choice(n_all, settings.max_samples,
                                                              replace=False))
        v, target = v[keep], target[keep]
    if len(v) < 2:
        raise SampleError(f"sindy: {len(v)} fit samples")
    scale_in, scale_out = _rms(v), _rms(target)
    z, y = v / scale_in, target / scale_out
    D = len(dofs)
    library = ps.PolynomialLibrary(degree=settings.degree, include_bias=True)
    optimizer = ps.STLSQ(threshold=settings.threshold, alpha=settings.alpha * len(z),
                         max_iter=settings.max_iter, unbias=settings.unbias)
    start = time.perf_counter()
    if settings.discrete_time:
        model = ps.DiscreteSINDy(optimizer=optimizer, feature_library=library)
        model.fit(z[:, :D], t=1, x_next=y, u=z[:, D:] if controls else None,
                  feature_names=names)
    else:
        model = ps.SINDy(optimizer=optimizer, feature_library=library)
        model.fit(z[:, :D], t=data.dt, x_dot=y, u=z[:, D:] if controls else None,
                  feature_names=names)
    wall = time.perf_counter() - start
    coef = np.asarray(model.coefficients(), dtype=np.float64)
    terms = list(model.get_feature_names())
    powers = np.asarray(model.feature_library.powers_)
    combos = _combinations(powers, len(names))
    printed = io.StringIO()
    model.print(precision=4, file=printed)
    pred = SindyPredictor(dofs, controls, terms, combos, coef, scale_in, scale_out,
                          settings.discrete_time, data.dt, settings=asdict(settings), sindy=model,
                          window_columns={c: data.inputs.index(c) for c in names
                                          if c not in SOURCE})
    pred.equations = _equation_strings(dofs, terms, pred.physical_coefficients(),
                                       settings.discrete_time)
    pred.equations_scaled = printed.getvalue().splitlines()
    es = data.es_windows
    err = pred.predict(es.x, es.state, es.rudders) - es.nu_next
    pred.info = {"samples": int(len(z)), "fit_samples": int(n_all), "seed": seed,
                 "terms": len(terms), "nonzero": int(np.count_nonzero(coef)),
                 "wall_s": wall,
                 "es_one_step_rmse": {d: float(e) for d, e in
                                      zip(dofs, np.sqrt(np.mean(err ** 2, axis=0)), strict=True)}}
    return pred


def save_sindy(model: SindyPredictor, path: Path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(model.to_dict(), indent=2))


def load_sindy(path: Path) -> SindyPredictor:
    return SindyPredictor.from_dict(json.loads(Path(path).read_text()))


# ---- SUBNET (deepSI) -------------------------------------------------------------------------

@settings(key="train.subnet")
class SubnetSettings:
    """How ``fit_subnet`` builds and trains deepSI's SUBNET (``conf/train/default.yaml``
    ``subnet``).

    ``nx``: latent state size; ``lag``: the encoder's past (na = nb samples of y and u; ``None``:
    the model window, what the plant hands ``predict``; at most the window); ``hidden_nodes`` /
    ``hidden_layers``: of each residual MLP (f, h, encoder; deepSI's defaults 64 / 2); ``T``: the
    truncated simulation length of the loss (steps); ``n_its`` Adam iterations of ``batch_size``
    segments (every ``stride``-th start) at learning rate ``lr``, validated every ``val_freq``
    iterations on the simulation of the early-stopping tails (the best is kept)."""

    nx: Count
    lag: Count | None
    hidden_nodes: Count
    hidden_layers: Count
    T: Count
    n_its: Count
    batch_size: Count
    stride: Count
    val_freq: Count
    lr: PositiveFloat
    verbose: bool


def _subnet_module(nu: int, ny: int, norm, cfg: dict):
    from deepSI import SUBNET
    from deepSI.networks import MLP_res_net

    nx, n, hn, hl = cfg["nx"], cfg["lag"], cfg["hidden_nodes"], cfg["hidden_layers"]
    mlp = lambda i, o: MLP_res_net(input_size=i, output_size=o, n_hidden_layers=hl,  # noqa: E731
                                   n_hidden_nodes=hn)
    return SUBNET(nu, ny, norm, nx=nx, nb=n, na=n,
                  f=norm.f(mlp([nx, nu], nx)), h=norm.h(mlp(nx, ny)),
                  encoder=norm.encoder(mlp([(n, nu), (n, ny)], nx)))


class SubnetPredictor:
    """A trained SUBNET as a one-step predictor that keeps its latent state.

    ``predict(x, state, rudders)`` at step k: when the call *continues* the previous one - same
    batch size, ``state``'s modelled DOFs equal to what the previous call returned and the window
    ``x`` the previous one shifted by one step, as ``EnsemblePlant.step`` hands them - the latent
    state steps, x_{k+1} = f(x_k, u_k); otherwise (first call, a ``reset()``, one-step evaluation
    on measured windows, another batch) it is encoded from the window, x_{k+1} = encoder(u, y over
    k-n+1..k). It returns y_{k+1} = h(x_{k+1}). ``keep_rows`` follows ``EnsemblePlant.keep``;
    ``stateful=False`` encodes on every call (SUBNET as a windowed one-step model).
    """

    name = "subnet"

    def __init__(self, net, dofs: list[str], controls: list[str], inputs: list[str], dt: float,
                 config: dict, info: dict | None = None, stateful: bool = True):
        import torch

        self._torch = torch
        self.net = net.eval()
        self.dofs, self.controls, self.inputs = list(dofs), list(controls), list(inputs)
        self.dt, self.config, self.info = float(dt), dict(config), dict(info or {})
        self.lag = int(config["lag"])
        self.stateful = bool(stateful)
        self._y_cols = [self.inputs.index(d) for d in self.dofs]
        self._u_cols = [self.inputs.index(c) for c in self.controls]
        self._u_index = np.array([SOURCE.index(c) for c in self.controls if c in SOURCE],
                                 dtype=np.intp)
        self._nu = np.array([STATE.index(d) for d in self.dofs], dtype=np.intp)
        self.reset()

    def _controls(self, x, state, rudders) -> np.ndarray:
        """(B, nu) the controls at step k: from the state and rudders, and the propeller speed
        (where it is one) from the window's last step."""
        if len(self._u_index) == len(self.controls):
            return _source(state, rudders, self._u_index)
        return _variables(x, state, rudders, self.controls, self.inputs)

    def reset(self) -> None:
        """Forget the latent state: the next ``predict`` encodes from its window."""
        self._latent = self._last_y = self._last_x = None
        self.encoded = 0  # calls that encoded / stepped since construction (diagnostics)
        self.stepped = 0

    def keep_rows(self, rows) -> None:
        if self._latent is not None:
            rows = list(rows)
            self._latent = self._latent[rows]
            self._last_y, self._last_x = self._last_y[rows], self._last_x[rows]

    def _continues(self, x: np.ndarray, state: np.ndarray) -> bool:
        if not self.stateful or self._latent is None or len(x) != len(self._last_y):
            return False
        return (x.shape == self._last_x.shape
                and np.array_equal(state[:, self._nu], self._last_y)
                and np.array_equal(x[:, :-1], self._last_x[:, 1:]))

    def encode(self, x: np.ndarray):
        """The latent state x_{k+1} of windows ``x`` (B, W, F) ending at step k."""
        torch = self._torch
        if x.shape[1] < self.lag:
            raise ValueError(f"subnet: window of {x.shape[1]} samples, the encoder needs "
                             f"{self.lag}")
        past = torch.as_tensor(np.ascontiguousarray(x[:, -self.lag:]), dtype=torch.float32)
        return self.net.encoder(past[:, :, self._u_cols], past[:, :, self._y_cols])

    def predict(self, x, state, rudders) -> np.ndarray:
        torch = self._torch
        x = np.asarray(x, dtype=np.float64)
        state = np.asarray(state, dtype=np.float64)
        with torch.inference_mode():
            if self._continues(x, state):
                u = torch.as_tensor(self._controls(x, state, rudders), dtype=torch.float32)
                latent = self.net.f(self._latent, u)
                self.stepped += 1
            else:
                latent = self.encode(x)
                self.encoded += 1
            y = self.net.h(latent).numpy().astype(np.float64)
        if self.stateful:
            self._latent, self._last_y, self._last_x = latent, y.copy(), x.copy()
        return y

    def simulate(self, x0: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """deepSI's own simulation: windows ``x0`` (B, W, F) ending at k and the controls
        (B, H, nu) at k..k+H-1 -> (B, H, D) outputs at k+1..k+H (``SUBNET.forward``)."""
        torch = self._torch
        past = torch.as_tensor(np.ascontiguousarray(x0[:, -self.lag:]), dtype=torch.float32)
        with torch.inference_mode():
            upast, ypast = past[:, :, self._u_cols], past[:, :, self._y_cols]
            fut = torch.as_tensor(np.asarray(controls), dtype=torch.float32)
            # forward's first output is h(encoder) = y_{k+1}; the controls it pairs with it are
            # u_{k+1}.., so shift by one: x_{k+1} = enc, x_{k+2} = f(x_{k+1}, u_{k+1}), ...
            y = self.net(upast, ypast, torch.cat([fut[:, 1:], fut[:, -1:]], dim=1))
        return y.numpy().astype(np.float64)

    def to_dict(self) -> dict:
        """Everything ``from_dict`` needs: the config, the normalisation and the weights (torch
        tensors: save with ``save_subnet``)."""
        norm = self.net.norm
        return {"kind": "subnet", "format": 1, "dofs": self.dofs, "controls": self.controls,
                "inputs": self.inputs, "dt": self.dt, "config": self.config,
                "norm": {k: getattr(norm, k).tolist() for k in ("umean", "ustd", "ymean", "ystd")},
                "info": self.info, "state_dict": self.net.state_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> SubnetPredictor:
        from deepSI.normalization import Norm

        if d.get("kind") != "subnet":
            raise ValueError(f"not a SUBNET model (kind {d.get('kind')!r})")
        n = d["norm"]
        norm = Norm(np.asarray(n["umean"]), np.asarray(n["ustd"]), np.asarray(n["ymean"]),
                    np.asarray(n["ystd"]), sampling_time=d["dt"])
        net = _subnet_module(len(d["controls"]), len(d["dofs"]), norm, d["config"])
        net.load_state_dict(d["state_dict"])
        return cls(net, d["dofs"], d["controls"], d["inputs"], d["dt"], d["config"], d["info"])


@dataclass
class _Sequences:
    train: list = field(default_factory=list)
    val: list = field(default_factory=list)


def subnet_sequences(data, lag: int, T: int):
    """deepSI ``Input_output_data`` of the training tests: each test's rows before its
    early-stopping cut (training), and its tail from ``lag`` rows before the cut (validation,
    cut to the shortest tail: deepSI simulates the validation sequences as one batch)."""
    from deepSI import Input_output_data

    from auvid.data.schema import column_array

    dofs, controls = split_variables(data.dofs, data.inputs)
    seq = _Sequences()
    for name, frame in data.tables.items():
        u = np.stack([column_array(frame, c) for c in controls], axis=1)
        y = np.stack([column_array(frame, d) for d in dofs], axis=1)
        cut = early_stopping_cut(len(frame), data.es_fraction)
        if cut < lag + T:
            raise SampleError(f"subnet: training test {name} has {cut} rows before its "
                              f"early-stopping cut, fewer than lag + T = {lag + T}")
        seq.train.append(Input_output_data(u[:cut], y[:cut], sampling_time=data.dt, name=name))
        start = max(cut - lag, 0)
        seq.val.append(Input_output_data(u[start:], y[start:], sampling_time=data.dt, name=name))
    shortest = min(len(s) for s in seq.val)
    if shortest <= lag:
        raise SampleError(f"subnet: an early-stopping tail has {shortest - lag} rows")
    seq.val = [s[:shortest] for s in seq.val]
    return seq


def fit_subnet(data, settings: SubnetSettings, seed: int | None = None
               ) -> SubnetPredictor:
    """Train deepSI's SUBNET on the training tests of ``data`` (see the module docstring).

    ``seed`` seeds the initial weights (torch's generator, restored afterwards); deepSI's
    ``fit`` draws its batches with its own fixed seed. Its checkpoints (written every
    validation) go to a temporary folder instead of ``~/.deepSI-checkpoints``; its progress
    output is kept (``info["log"]``) unless ``settings.verbose``."""
    import deepSI
    import deepSI.fitting
    import torch
    from deepSI.normalization import Norm

    dofs, controls = split_variables(data.dofs, data.inputs)
    if not controls:
        raise SampleError(f"subnet: model.inputs {data.inputs} has no input beyond the modelled "
                          f"DOFs {dofs} (rudders, angles): SUBNET needs an input u")
    lag = int(settings.lag or data.window)
    if lag > data.window:
        raise SampleError(f"subnet.lag={lag} is longer than the model window {data.window} "
                          "that the plant hands predict")
    seq = subnet_sequences(data, lag, settings.T)
    u = np.concatenate([s.u for s in seq.train])
    y = np.concatenate([s.y for s in seq.train])
    safe = lambda s: np.where(s > 1e-12, s, 1.0)  # noqa: E731
    norm = Norm(u.mean(0), safe(u.std(0)), y.mean(0), safe(y.std(0)), sampling_time=data.dt)
    cfg = {"nx": int(settings.nx), "lag": lag, "hidden_nodes": int(settings.hidden_nodes),
           "hidden_layers": int(settings.hidden_layers)}
    with torch.random.fork_rng(devices=[]):
        if seed is not None:
            torch.manual_seed(int(seed))
        net = _subnet_module(len(controls), len(dofs), norm, cfg)
    log = io.StringIO()
    quiet = (contextlib.nullcontext() if settings.verbose else
             _redirect(log))
    original_dir = deepSI.fitting.get_checkpoint_dir
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="auvid-subnet-") as tmp, quiet:
        deepSI.fitting.get_checkpoint_dir = lambda: tmp
        try:
            result = deepSI.fit(net, seq.train, seq.val, n_its=int(settings.n_its),
                                T=int(settings.T), batch_size=int(settings.batch_size),
                                stride=int(settings.stride), val_freq=int(settings.val_freq),
                                optimizer=torch.optim.Adam(net.parameters(), lr=settings.lr))
        finally:
            deepSI.fitting.get_checkpoint_dir = original_dir
    wall = time.perf_counter() - start
    nrms_val = np.asarray(result["NRMS_val"], dtype=float)
    info = {"seed": seed, "wall_s": wall, "n_its": int(settings.n_its),
            "val_freq": int(settings.val_freq),
            "nrms_val": nrms_val.tolist(),
            "nrms_train": np.asarray(result["NRMS_train"], dtype=float).tolist(),
            "best_val_nrms": float(np.nanmin(nrms_val)) if nrms_val.size else float("nan"),
            "best_it": int(np.nanargmin(nrms_val) * settings.val_freq) if nrms_val.size else 0,
            "train_sequences": len(seq.train), "val_sequences": len(seq.val),
            "val_rows": len(seq.val[0]), "settings": asdict(settings),
            "log": log.getvalue()[-4000:]}
    return SubnetPredictor(net.eval(), dofs, controls, data.inputs, data.dt, cfg, info)


@contextlib.contextmanager
def _redirect(buffer: io.StringIO):
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        yield


def save_subnet(model: SubnetPredictor, path: Path) -> None:
    import torch

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.save(model.to_dict(), Path(path))


def load_subnet(path: Path) -> SubnetPredictor:
    import torch

    return SubnetPredictor.from_dict(torch.load(Path(path), weights_only=True))


__all__ = ["SindySettings", "SindyPredictor", "fit_sindy", "save_sindy", "load_sindy",
           "SubnetSettings", "SubnetPredictor", "fit_subnet", "save_subnet", "load_subnet",
           "split_variables", "subnet_sequences"]
