"""Samples for the per-DOF models: sliding windows of inputs, the next-step target, scaling, envelope.

One sample at time k is the window of inputs over k-W+1..k (states and the rudders applied at k)
and the target of one DOF at k+1 (Eq. 15: x_{k+1} = F(x_k, delta_k)). The target is the increment
nu_{k+1} - nu_k by default (``target: increment``): at 25 Hz the next value is almost the current
one, so learning the increment puts the whole model capacity on the dynamics.

Pure numpy: no Hydra, MLflow or Lightning here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvid.data.schema import NU, OPTIONAL_COLUMNS, RUDDERS, STATE, column_array

TARGETS = ("increment", "next")
# what a plant can feed back: the 12-state, the two rudders and the propeller speed
INPUT_COLUMNS = STATE + RUDDERS + OPTIONAL_COLUMNS


class SampleError(ValueError):
    """Impossible sample settings or data too short for them; the message names the value."""


def check_inputs(inputs: list[str], dofs: list[str]) -> None:
    bad = [c for c in inputs if c not in INPUT_COLUMNS]
    if bad:
        raise SampleError(f"model.inputs: {bad} are not state/actuator columns "
                          f"{list(INPUT_COLUMNS)}")
    missing = [d for d in dofs if d not in inputs]
    if missing:
        raise SampleError(f"model.inputs {inputs} must contain every modelled DOF (missing {missing})")
    if len(set(inputs)) != len(inputs):
        raise SampleError(f"model.inputs {inputs} lists a column twice")


@dataclass
class Windows:
    """Raw (unscaled) samples of one or more tests, all DOFs at once."""

    x: np.ndarray  # (N, W, F) inputs
    nu_now: np.ndarray  # (N, D) the modelled DOFs at k
    nu_next: np.ndarray  # (N, D) the modelled DOFs at k+1
    test: np.ndarray  # (N,) index of the test each sample came from
    k: np.ndarray  # (N,) row of time k in its test
    state: np.ndarray  # (N, 12) the state at k (absent DOFs are 0)
    rudders: np.ndarray  # (N, 2) the rudders at k
    increment: np.ndarray | None = None  # (N, D) increment target (smoothed, see windows_of_test)


FIELDS = ("x", "nu_now", "nu_next", "test", "k", "state", "rudders", "increment")


def windows_of_test(frame, inputs: list[str], dofs: list[str], window: int, name: str = "test",
                 start: int = 0, stop: int | None = None, smoothing: int = 1) -> Windows:
    """All windows whose time k lies in rows [start + W - 1, stop - 1) of one test.

    The increment target nu_{k+1} - nu_k is estimated by the central difference of half-width
    h = ``smoothing`` around k + 1/2, (nu_{k+h} - nu_{k+1-h}) / (2h - 1): the same quantity with
    its noise cut by about 2h - 1 and no lag (h = 1 is the plain difference). Near the end of
    rows [start, stop) h shrinks so that no target reaches beyond them.
    """
    feats = np.stack([column_array(frame, c) for c in inputs], axis=1)
    nu = np.stack([column_array(frame, d) for d in dofs], axis=1)
    stop = len(frame) if stop is None else stop
    ks = np.arange(start + window - 1, stop - 1)
    if ks.size == 0:
        raise SampleError(f"{name}: rows {start}..{stop} are too few for window {window} "
                          f"(need at least {window + 1})")
    idx = ks[:, None] + np.arange(-window + 1, 1)[None, :]
    state = np.stack([column_array(frame, c) if c in frame.columns else np.zeros(len(frame))
                      for c in STATE], axis=1)
    rudders = np.stack([column_array(frame, c) for c in RUDDERS], axis=1)
    if smoothing < 1:
        raise SampleError(f"model.target_smoothing={smoothing} must be >= 1")
    h = np.minimum(np.minimum(smoothing, stop - 1 - ks), ks + 1)
    increment = (nu[ks + h] - nu[ks + 1 - h]) / (2 * h - 1)[:, None]
    return Windows(x=feats[idx], nu_now=nu[ks], nu_next=nu[ks + 1], test=np.zeros(ks.size, int),
                   k=ks, state=state[ks], rudders=rudders[ks], increment=increment)


def concat(parts: list[Windows]) -> Windows:
    for i, p in enumerate(parts):
        p.test = np.full(p.k.size, i)
    return Windows(*(np.concatenate([getattr(p, f) for p in parts]) for f in FIELDS))


def every_nth(w: Windows, stride: int) -> Windows:
    """Every ``stride``-th sample (neighbouring windows at 25 Hz are nearly the same sample)."""
    if stride < 1:
        raise SampleError(f"train.window_stride={stride} must be >= 1")
    sl = slice(None, None, stride)
    return Windows(*(getattr(w, f)[sl] for f in FIELDS))


def target_of(w: Windows, target: str) -> np.ndarray:
    """(N, D) physical target: increment nu_{k+1} - nu_k, or the next value nu_{k+1}."""
    if target == "increment":
        return w.nu_next - w.nu_now if w.increment is None else w.increment.copy()
    if target == "next":
        return w.nu_next.copy()
    raise SampleError(f"model.target {target!r} is not one of {TARGETS}")


@dataclass
class Scaler:
    """Standardisation from training samples only: inputs per feature, targets per DOF."""

    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray) -> Scaler:
        flat = x.reshape(-1, x.shape[-1])
        return cls(flat.mean(0), _safe_std(flat), y.mean(0), _safe_std(y))

    def x(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.x_mean) / self.x_std).astype(np.float32)

    def to_dict(self) -> dict:
        return {k: np.asarray(v).tolist() for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, d: dict) -> Scaler:
        return cls(**{k: np.asarray(v, dtype=float) for k, v in d.items()})


def _safe_std(a: np.ndarray) -> np.ndarray:
    s = a.std(0)
    # A column that never moves (e.g. roll rate in a planar test) would divide by zero.
    return np.where(s > 1e-12, s, 1.0)


@dataclass
class Envelope:
    """Per-input range seen in training, widened by ``margin`` x range on each side."""

    names: list[str]
    low: np.ndarray
    high: np.ndarray
    margin: float = 0.25
    lo_data: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hi_data: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def fit(cls, x: np.ndarray, names: list[str], margin: float) -> Envelope:
        flat = x.reshape(-1, x.shape[-1])
        lo, hi = flat.min(0), flat.max(0)
        span = np.maximum(hi - lo, 1e-6)
        return cls(list(names), lo - margin * span, hi + margin * span, margin, lo, hi)

    def violation(self, feats: np.ndarray) -> tuple[int, int] | None:
        """(row, column) of the first feature outside the envelope, or None. feats: (B, F)."""
        bad = (feats < self.low) | (feats > self.high) | ~np.isfinite(feats)
        if not bad.any():
            return None
        b, c = np.argwhere(bad)[0]
        return int(b), int(c)

    def to_dict(self) -> dict:
        return {"names": self.names, "low": self.low.tolist(), "high": self.high.tolist(),
                "margin": self.margin, "lo_data": np.asarray(self.lo_data).tolist(),
                "hi_data": np.asarray(self.hi_data).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> Envelope:
        return cls(list(d["names"]), np.asarray(d["low"]), np.asarray(d["high"]), d["margin"],
                   np.asarray(d.get("lo_data", [])), np.asarray(d.get("hi_data", [])))


def early_stopping_cut(rows: int, es_fraction: float) -> int:
    """First row of a training test's early-stopping tail (its last ``es_fraction``)."""
    if not 0.0 < es_fraction < 0.9:
        raise SampleError(f"train.early_stopping_fraction={es_fraction} must be in (0, 0.9)")
    return int(round(rows * (1.0 - es_fraction)))


def split_training_tests(tables: dict, inputs: list[str], dofs: list[str], window: int,
                         es_fraction: float, smoothing: int = 1) -> tuple[Windows, Windows]:
    """Fit / early-stopping samples from the training tests: the last ``es_fraction`` of every test
    (time-contiguous, so overlapping windows never straddle the two) is held out for early stopping."""
    fit, es = [], []
    for name, frame in tables.items():
        n = len(frame)
        cut = early_stopping_cut(n, es_fraction)
        fit.append(windows_of_test(frame, inputs, dofs, window, name, 0, cut, smoothing))
        es.append(windows_of_test(frame, inputs, dofs, window, name, cut - window + 1, n,
                                  smoothing))
    return concat(fit), concat(es)


def segments_of_test(frame, inputs: list[str], window: int, horizon: int, start: int = 0,
                     stop: int | None = None, stride: int = 1) -> np.ndarray:
    """(N, W + H, F) raw input segments of one test for H-step rollouts, all inside rows
    [start, stop): a segment's first W rows are the initial window, the next H its targets."""
    feats = np.stack([column_array(frame, c) for c in inputs], axis=1)
    stop = len(frame) if stop is None else stop
    starts = np.arange(start, stop - window - horizon + 1, max(int(stride), 1))
    if starts.size == 0:
        return np.zeros((0, window + horizon, len(inputs)))
    return feats[starts[:, None] + np.arange(window + horizon)[None, :]]


def split_training_segments(tables: dict, inputs: list[str], window: int, horizon: int,
                            es_fraction: float, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Fit / early-stopping rollout segments, cut where ``split_training_tests`` cuts: a fit
    segment ends before the cut, an early-stopping one predicts only rows after it."""
    fit, es = [], []
    for frame in tables.values():
        cut = early_stopping_cut(len(frame), es_fraction)
        fit.append(segments_of_test(frame, inputs, window, horizon, 0, cut, stride))
        es.append(segments_of_test(frame, inputs, window, horizon, max(cut - window, 0),
                                   len(frame), stride))
    return np.concatenate(fit), np.concatenate(es)


__all__ = ["NU", "Windows", "Scaler", "Envelope", "windows_of_test", "concat", "target_of",
           "split_training_tests", "early_stopping_cut", "segments_of_test", "split_training_segments", "check_inputs",
           "SampleError", "TARGETS", "INPUT_COLUMNS"]
