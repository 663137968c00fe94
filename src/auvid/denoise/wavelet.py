"""Wavelet threshold denoising over PyWavelets (Mei et al. 2024, Section 2.1).

Signals are 1-D arrays or 2-D arrays with one signal per row (all rows the same length); the
transform runs along the last axis, so a whole batch of channels goes through each PyWavelets call.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pywt

from auvid.denoise.noise import LevelNoise, level_noise, unit_stats, white_variance
from auvid.denoise.thresholds import Threshold, get_threshold, mad_sigma, universal_threshold

# The wavelet bases the paper compares (Section 2.2, Table 1).
PAPER_BASES = ("haar", "db3", "bior2.4", "coif3", "sym2", "dmey", "rbio2.4")
BOUNDARY_MODES = tuple(pywt.Modes.modes)
# How lambda is set per level: the paper's universal threshold (finest-level MAD, one lambda for
# every level), per-level MAD (Johnstone & Silverman 1997), or per level from the noise model
# (white part from the finest MAD, drift from the sensor spec; auvid.denoise.noise).
LAMBDA_RULES = ("universal", "level_mad", "noise_model")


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


def check_lambda_rule(rule: str) -> str:
    if rule not in LAMBDA_RULES:
        raise ValueError(f"unknown lambda rule {rule!r}: choose one of {list(LAMBDA_RULES)}")
    return rule


def thresholds(details: list[np.ndarray], n: int, rule: str = "universal",
               noise: LevelNoise | None = None) -> list[np.ndarray]:
    """One threshold per row for each detail level (finest first), shape ``(rows, 1)`` each.

    ``universal``: sigma from the finest level, the same lambda at every level (the paper).
    ``level_mad``: sigma from each level's own coefficients (Johnstone & Silverman 1997).
    ``noise_model``: ``lambda_j = sigma_j sqrt(2 ln N)`` with ``sigma_j`` the noise model's std of
    level ``j`` (``noise``, see :func:`auvid.denoise.noise.level_noise`).
    """
    check_lambda_rule(rule)
    if rule == "level_mad":
        return [universal_threshold(mad_sigma(d), n)[..., None] for d in details]
    if rule == "noise_model":
        if noise is None:
            raise ValueError("lambda rule 'noise_model' needs the per-level noise variances")
        return [universal_threshold(s[:, 0], n)[..., None] for s in noise.sigma()[:len(details)]]
    lam = universal_threshold(mad_sigma(details[0]), n)[..., None]
    return [lam] * len(details)


def noise_of(y: np.ndarray, basis: str, mode: str,
             colored: tuple[np.ndarray, float] | None = None) -> LevelNoise:
    """The noise model of rows ``y``: white variance from the data, ``colored`` = (Gauss-Markov
    variance per row, correlation time in samples) from the sensor spec, or white only."""
    cvar, tau = (None, None) if colored is None else colored
    return level_noise(y.shape[-1], basis, mode, white_variance(y), cvar, tau)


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
            mode: str = "symmetric", lambda_rule: str = "universal", alpha: float = 2.0,
            gamma: float = 0.5,
            colored: tuple[np.ndarray, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Denoise ``y`` (1-D or rows) with one basis and level; returns ``(denoised, lambda)``.

    ``lambda`` has one value per row (the finest level's threshold when level dependent). The
    level is capped at :func:`max_level` for the signal length. ``colored``: see :func:`noise_of`.
    """
    thr = threshold if isinstance(threshold, Threshold) else get_threshold(threshold, alpha, gamma)
    check_mode(mode)
    check_lambda_rule(lambda_rule)
    y = check_signal(y, basis)
    one = y.ndim == 1
    y = np.atleast_2d(y)
    n = y.shape[-1]
    level = min(int(level), max_level(n, basis))
    coeffs = pywt.wavedec(y, basis, mode=mode, level=level, axis=-1)
    details = coeffs[:0:-1]  # finest first
    noise = noise_of(y, basis, mode, colored) if lambda_rule == "noise_model" else None
    lams = thresholds(details, n, lambda_rule, noise)
    kept = [thr(d, lam) for d, lam in zip(details, lams, strict=True)]
    out, lam = reconstruct(coeffs[0], kept, basis, mode, n), lams[0][..., 0]
    return (out[0], lam[0]) if one else (out, lam)


@dataclass
class LevelResult:
    level: int  # the level used (requested level capped at max_level)
    denoised: np.ndarray  # (rows, n)
    divergence: np.ndarray | None  # (rows,) sum_i d x_hat_i / d y_i (for fixed thresholds)
    lam: np.ndarray  # (rows,) finest-level threshold
    noise_div: np.ndarray | None = None  # (rows,) tr(Sigma J), J the denoiser's Jacobian
    noise_trace: np.ndarray | None = None  # (rows,) tr(Sigma), the noise energy expected


def transform_gain(n: int, basis: str, mode: str, level: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Diagonal of ``W R`` (decomposition after reconstruction) for each coefficient of a depth-
    ``level`` transform of a length-``n`` signal: ``(approx gain, [detail gain per level, finest
    first])``, exact (:func:`auvid.denoise.noise.unit_stats`).

    Why: the denoiser is ``x_hat = R eta(W y)``, so its divergence (the trace of its Jacobian) is
    ``trace(R D W) = sum_i eta'(w_i) (W R)_ii`` with ``D = diag(eta')``. ``W R`` is the identity for
    an orthogonal, non-redundant transform and close to it otherwise (boundary extension, the
    biorthogonal and the near-orthogonal dmey filters).
    """
    st = unit_stats(n, basis, mode, None)
    return st.white_gain_approx[level - 1], st.white_gain_detail[:level]


def level_sweep(y: np.ndarray, basis: str, levels: list[int], threshold: Threshold,
                mode: str = "symmetric", lambda_rule: str = "universal", risk: bool = False,
                colored: tuple[np.ndarray, float] | None = None,
                noise: LevelNoise | None = None) -> Iterator[LevelResult]:
    """Denoise rows ``y`` at every level in ``levels`` from one decomposition per basis.

    The decomposition to the deepest level also holds every shallower one (``Cascade``), and the
    thresholded details of a level are the same whatever the depth, so each level costs one
    reconstruction. With ``risk`` each result also carries what the risk estimates need, exactly:
    the divergence for fixed thresholds ``sum_i eta'(w_i) (W R)_ii`` (GCV; white SURE) and, for
    the noise model (white, or white + Gauss-Markov with ``colored``), ``tr(Sigma J) = sum_i
    eta'(w_i) (W Sigma R)_ii`` and ``tr(Sigma)`` (:mod:`auvid.denoise.noise`). ``noise``: a
    given noise model instead of the one estimated from ``y`` (:func:`noise_of`).
    """
    rows, n = y.shape
    top = min(max(levels), max_level(n, basis))
    if top < 1:
        check_signal(y, basis)  # raises: too short for one level
    cascade = Cascade.of(y, basis, top, mode)
    check_lambda_rule(lambda_rule)
    if noise is None and (risk or lambda_rule == "noise_model"):
        noise = noise_of(y, basis, mode, colored)
    lams = thresholds(cascade.detail, n, lambda_rule, noise)
    kept = [threshold(d, lam) for d, lam in zip(cascade.detail, lams, strict=True)]
    white = noise.stats if risk else None  # its white part: the same for every noise model
    slopes = [threshold.derivative(d, lam) for d, lam in zip(cascade.detail, lams, strict=True)] \
        if risk else []
    # per detail level: eta' weighted by the white gain (divergence) and by (W Sigma R)_ii
    div_d = [np.sum(sl * white.white_gain_detail[j], axis=-1) for j, sl in enumerate(slopes)]
    risk_d = [np.sum(sl * noise.gain_detail(j), axis=-1) for j, sl in enumerate(slopes)]
    for requested in levels:
        level = min(requested, top)
        out = reconstruct(cascade.approx[level - 1], kept[:level], basis, mode, n)
        div = tr_sj = None
        if risk:
            div = np.full(rows, white.white_gain_approx[level - 1].sum()) + sum(div_d[:level])
            tr_sj = noise.gain_approx(level).sum(axis=-1) + sum(risk_d[:level])
        yield LevelResult(level, out, div, lams[0][:, 0], tr_sj,
                          None if noise is None else noise.trace)
