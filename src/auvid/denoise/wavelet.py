"""Wavelet threshold denoising over PyWavelets (Mei et al. 2024, Section 2.1).

Signals are 1-D arrays or 2-D arrays with one signal per row (all rows the same length); the
transform runs along the last axis, so a whole batch of channels goes through each PyWavelets call.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pywt

from auvid.denoise.thresholds import Threshold, get_threshold, mad_sigma, universal_threshold

# The wavelet bases the paper compares (Section 2.2, Table 1).
PAPER_BASES = ("haar", "db3", "bior2.4", "coif3", "sym2", "dmey", "rbio2.4")
BOUNDARY_MODES = tuple(pywt.Modes.modes)


def check_basis(name: str) -> pywt.Wavelet:
    """The discrete wavelet called ``name``, or a ``ValueError`` that lists the valid names."""
    if name not in pywt.wavelist(kind="discrete"):
        raise ValueError(f"unknown wavelet basis {name!r}: use a discrete PyWavelets wavelet, e.g. "
                         f"{list(PAPER_BASES)} (all: pywt.wavelist(kind='discrete'))")
    return pywt.Wavelet(name)


def check_mode(mode: str) -> str:
    if mode not in BOUNDARY_MODES:
        raise ValueError(f"unknown boundary mode {mode!r}: choose one of {list(BOUNDARY_MODES)}")
    return mode


def max_level(n: int, basis: str) -> int:
    """The deepest level PyWavelets decomposes a length-``n`` signal to without boundary-only levels."""
    return pywt.dwt_max_level(n, check_basis(basis).dec_len)


def check_signal(y: np.ndarray, basis: str, what: str = "signal") -> np.ndarray:
    """A float copy of ``y`` after checking it is finite and long enough for one level of ``basis``."""
    y = np.array(y, dtype=float)
    if y.ndim not in (1, 2):
        raise ValueError(f"{what}: expected a 1-D signal or 2-D rows of signals, got shape {y.shape}")
    bad = ~np.isfinite(y)
    if bad.any():
        rows = np.atleast_2d(bad)
        what_bad = "all NaN/inf" if rows.all(axis=-1).any() else f"{int(bad.sum())} NaN/inf values"
        raise ValueError(f"{what}: {what_bad}; fill or drop them before denoising")
    n = y.shape[-1]
    if max_level(n, basis) < 1:
        need = check_basis(basis).dec_len * 2
        raise ValueError(f"{what}: {n} samples are shorter than one {basis} decomposition level "
                         f"(needs at least {need})")
    return y


def thresholds(details: list[np.ndarray], n: int, level_dependent: bool = False) -> list[np.ndarray]:
    """One threshold per row for each detail level (finest first), shape ``(rows, 1)`` each.

    Universal: sigma from the finest level, the same lambda at every level (the paper). Level
    dependent: sigma from each level's own coefficients (Johnstone & Silverman 1997).
    """
    if level_dependent:
        return [universal_threshold(mad_sigma(d), n)[..., None] for d in details]
    lam = universal_threshold(mad_sigma(details[0]), n)[..., None]
    return [lam] * len(details)


@dataclass
class Cascade:
    """A decomposition to ``depth`` levels kept at every level: ``approx[j]``, ``detail[j]`` for
    level ``j + 1`` (finest first). ``wavedec`` at level ``L`` is ``[approx[L-1], detail[L-1], ...,
    detail[0]]``, so one cascade to the deepest level serves every shallower level as well."""

    approx: list[np.ndarray]
    detail: list[np.ndarray]

    @classmethod
    def of(cls, y: np.ndarray, basis: str, depth: int, mode: str) -> Cascade:
        approx, detail, a = [], [], y
        for _ in range(depth):
            a, d = pywt.dwt(a, basis, mode=mode, axis=-1)
            approx.append(a)
            detail.append(d)
        return cls(approx, detail)


def reconstruct(approx: np.ndarray, details_finest_first: list[np.ndarray], basis: str, mode: str,
                n: int) -> np.ndarray:
    coeffs = [approx, *details_finest_first[::-1]]
    return pywt.waverec(coeffs, basis, mode=mode, axis=-1)[..., :n]


def denoise(y, basis: str, level: int, threshold: str | Threshold = "improved",
            mode: str = "symmetric", level_dependent: bool = False, alpha: float = 2.0,
            gamma: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Denoise ``y`` (1-D or rows) with one basis and level; returns ``(denoised, lambda)``.

    ``lambda`` has one value per row (the finest level's threshold when level dependent). The
    level is capped at :func:`max_level` for the signal length.
    """
    thr = threshold if isinstance(threshold, Threshold) else get_threshold(threshold, alpha, gamma)
    check_mode(mode)
    y = check_signal(y, basis)
    n = y.shape[-1]
    level = min(int(level), max_level(n, basis))
    coeffs = pywt.wavedec(y, basis, mode=mode, level=level, axis=-1)
    details = coeffs[:0:-1]  # finest first
    lams = thresholds(details, n, level_dependent)
    kept = [thr(d, lam) for d, lam in zip(details, lams, strict=True)]
    return reconstruct(coeffs[0], kept, basis, mode, n), lams[0][..., 0]


@dataclass
class LevelResult:
    level: int  # the level used (requested level capped at max_level)
    denoised: np.ndarray  # (rows, n)
    divergence: np.ndarray | None  # (rows,) sum_i d x_hat_i / d y_i (for fixed thresholds)
    lam: np.ndarray  # (rows,) finest-level threshold


def transform_gain(n: int, basis: str, mode: str, level: int, probes: int,
                   rng: np.random.Generator) -> tuple[np.ndarray, list[np.ndarray]]:
    """Diagonal of ``W R`` (decomposition after reconstruction) for each coefficient of a depth-
    ``level`` transform of a length-``n`` signal: ``(approx gain, [detail gain per level, finest
    first])``.

    Why: the denoiser is ``x_hat = R eta(W y)``, so its divergence (the trace of its Jacobian) is
    ``trace(R D W) = sum_i eta'(w_i) (W R)_ii`` with ``D = diag(eta')``. ``W R`` is the identity for
    an orthogonal, non-redundant transform and close to it otherwise (boundary extension, the
    biorthogonal and the near-orthogonal dmey filters); its diagonal depends only on ``n``, basis,
    mode and level - not on the data - and is estimated with Rademacher probes ``z`` as
    ``mean(z * W R z)`` (Bekas, Kokiopoulou & Saad 2007). Because the off-diagonal of ``W R`` is
    small, a few probes give it almost exactly (exactly for an orthogonal periodized transform).
    """
    sizes, m = [], n
    for _ in range(level):
        m = pywt.dwt_coeff_len(m, pywt.Wavelet(basis).dec_len, mode)
        sizes.append(m)
    z_approx = _rademacher(rng, (probes, sizes[-1]))
    z_detail = [_rademacher(rng, (probes, size)) for size in sizes]
    back = Cascade.of(reconstruct(z_approx, z_detail, basis, mode, n), basis, level, mode)
    g_approx = np.mean(back.approx[-1] * z_approx, axis=0)
    g_detail = [np.mean(b * z, axis=0) for b, z in zip(back.detail, z_detail, strict=True)]
    return g_approx, g_detail


def _rademacher(rng: np.random.Generator, shape) -> np.ndarray:
    return 2.0 * rng.integers(0, 2, size=shape) - 1.0


PROBE_SAMPLES = 16384  # probes x signal length for transform_gain, at least


def probes_for(n: int, probes: int) -> int:
    """How many probes :func:`transform_gain` uses for a length-``n`` signal: at least ``probes``,
    more for short signals. The gain's error sits at the boundaries and does not shrink with ``n``,
    while its weight in a mean squared error does (as ``1/n``), so short tests need more probes
    and their probes are cheap."""
    return max(probes, -(-PROBE_SAMPLES // n)) if probes else 0


def level_sweep(y: np.ndarray, basis: str, levels: list[int], threshold: Threshold,
                mode: str = "symmetric", level_dependent: bool = False, probes: int = 0,
                rng: np.random.Generator | None = None) -> Iterator[LevelResult]:
    """Denoise rows ``y`` at every level in ``levels`` from one decomposition per basis.

    The decomposition to the deepest level also holds every shallower one (``Cascade``), and the
    thresholded details of a level are the same whatever the depth, so each level costs one
    reconstruction. With ``probes > 0`` each result also carries the denoiser's divergence for
    fixed thresholds, ``sum_i eta'(w_i) (W R)_ii`` (see :func:`transform_gain`), which Stein's
    unbiased risk estimate needs.
    """
    rows, n = y.shape
    top = min(max(levels), max_level(n, basis))
    if top < 1:
        check_signal(y, basis)  # raises: too short for one level
    rng = rng if rng is not None else np.random.default_rng(0)
    cascade = Cascade.of(y, basis, top, mode)
    lams = thresholds(cascade.detail, n, level_dependent)
    kept = [threshold(d, lam) for d, lam in zip(cascade.detail, lams, strict=True)]
    slopes = [threshold.derivative(d, lam) for d, lam in zip(cascade.detail, lams, strict=True)] \
        if probes else []
    used = sorted({min(requested, top) for requested in levels})
    gains = {L: transform_gain(n, basis, mode, L, probes_for(n, probes), rng) for L in used} \
        if probes else {}
    # a detail level's gain does not depend on the depth: pool its estimates from every depth
    detail_gain = [np.mean([gains[L][1][j] for L in used if L > j], axis=0)
                   for j in range(max(used))] if probes else []
    for requested in levels:
        level = min(requested, top)
        out = reconstruct(cascade.approx[level - 1], kept[:level], basis, mode, n)
        div = None
        if probes:
            div = np.full(rows, gains[level][0].sum())
            for slope, g in zip(slopes[:level], detail_gain, strict=False):
                div = div + slope @ g
        yield LevelResult(level, out, div, lams[0][:, 0])
