"""Wavelet threshold functions (Mei et al. 2024, Eq. 2-4) and the universal threshold value.

Every function maps wavelet coefficients ``w`` to estimated coefficients ``w_hat`` elementwise;
``lam`` is a scalar or an array that broadcasts against ``w`` (one threshold per row, per level).
Each function comes with its derivative ``d w_hat / d w``, which the truth-free selection rule
(Stein's unbiased risk estimate, :mod:`auvid.denoise.sweep`) needs for the divergence of the
denoiser.

A zero threshold (a noise-free, e.g. constant, channel) leaves the coefficients unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Robust noise scale: sigma = median(|d|) / 0.6745 (Donoho & Johnstone 1994, "Ideal spatial
# adaptation by wavelet shrinkage"); 0.6745 is the 0.75 quantile of the standard normal.
MAD_TO_SIGMA = 0.6745

ALPHA = 2.0  # Eq. 4 adjustment parameters as chosen in the paper (Section 2.1)
GAMMA = 0.5
RATE = 10.0  # the "10" in the lower branch of Eq. 4


def _safe_lam(lam, w):
    lam = np.broadcast_to(np.asarray(lam, dtype=float), np.shape(w))
    zero = lam <= 0
    return np.where(zero, 1.0, lam), zero


def hard(w, lam):
    """Eq. 2: keep a coefficient whose magnitude reaches the threshold, zero it otherwise."""
    w = np.asarray(w, dtype=float)
    return np.where(np.abs(w) >= lam, w, 0.0)


def hard_derivative(w, lam):
    # The jump at |w| = lambda is a point mass that Stein's formula cannot see; it is left out.
    return (np.abs(np.asarray(w, dtype=float)) >= lam).astype(float)


def soft(w, lam):
    """Eq. 3: shrink every kept coefficient towards zero by the threshold."""
    w = np.asarray(w, dtype=float)
    return np.sign(w) * np.maximum(np.abs(w) - lam, 0.0)


def soft_derivative(w, lam):
    return (np.abs(np.asarray(w, dtype=float)) > lam).astype(float)


def improved(w, lam, alpha: float = ALPHA, gamma: float = GAMMA, rate: float = RATE):
    r"""Eq. 4, the improved threshold function of the paper, as reconstructed here.

    The paper's text of Eq. 4 lost its bars, minus signs and fraction bars; what survives is::

        sgn(w) (w  lam 1+alpha x gamma w2 lam2),      w 3 lam        (3 is a lost >=)
        sgn(w) x alpha 1+alpha x e 10 x (w lam),      w < lam

    Reading (with ``u = |w| / lam``, so that the function does not depend on the signal's units)::

        w_hat = sgn(w) * (|w| - lam / (1 + alpha) * gamma ** (u**2 - 1))        |w| >= lam
        w_hat = sgn(w) * alpha / (1 + alpha) * lam * exp(rate * (u - 1))       |w| <  lam

    Derivation of the reading. At ``|w| = lam`` the upper branch gives
    ``lam - lam / (1 + alpha) * gamma**0 = lam * alpha / (1 + alpha)``. The surviving lower branch
    ``alpha / (1 + alpha) * e**(10 (|w| - lam))`` equals ``alpha / (1 + alpha)`` there, so the
    branches meet (the function's point, continuity) exactly when the lower branch carries the lost
    factor ``lam``. The exponents ``w**2 - lam**2`` and ``10 (|w| - lam)`` are written here divided by
    ``lam**2`` and ``lam``: literally they carry units (m^2/s^2, m/s), so the shape of the function would
    change with the units of the signal; normalised, the curve is the same for every channel and
    reduces to the printed exponents for ``lam = 1`` (the threshold-curve figure, Figure 1a).

    The other reading of the upper branch, ``|w| - lam / (1 + alpha * gamma ** (u**2 - 1))`` (the
    whole ``1 + alpha * gamma**...`` as the denominator), meets the lower branch at the same point
    and is odd as well, but tends to the soft threshold ``|w| - lam`` for ``|w| >> lam``. It is not
    used: (a) the lower branch prints ``alpha / (1 + alpha) x e**...``, a fraction followed by
    ``x``, and the upper branch read the same way is ``lam / (1 + alpha) x gamma**...``; (b) the
    paper introduces the function to avoid the soft threshold's deviation from the data (Section
    2.1), which that reading keeps for large coefficients; (c) measured on the default simulated
    training set it is not better (docs/method.md, "The other reading of Eq. 4").

    Consequences: odd symmetry (``w_hat(-w) = -w_hat(w)``); continuous at ``|w| = lam``;
    ``w_hat - w -> 0`` for ``|w| >> lam`` because ``0 < gamma < 1`` (no soft-threshold bias, like the
    hard threshold there); below the threshold coefficients decay smoothly to
    ``alpha / (1 + alpha) * lam * exp(-rate)`` (4.5e-5 lam for the defaults) at ``w -> 0``, so the
    function has a negligible jump at ``w = 0`` itself (``sgn(0) = 0``).
    """
    if not 0.0 < gamma < 1.0:
        raise ValueError(f"improved threshold: gamma must lie in (0, 1), got {gamma}")
    if alpha <= -1.0:
        raise ValueError(f"improved threshold: alpha must be > -1, got {alpha}")
    w = np.asarray(w, dtype=float)
    safe, zero = _safe_lam(lam, w)
    u = np.abs(w) / safe
    with np.errstate(over="ignore", under="ignore"):
        upper = np.abs(w) - safe / (1.0 + alpha) * gamma ** (u * u - 1.0)  # Eq. 4, |w| >= lambda
        lower = alpha / (1.0 + alpha) * safe * np.exp(rate * (u - 1.0))  # Eq. 4, |w| < lambda
    out = np.sign(w) * np.where(u >= 1.0, upper, lower)
    return np.where(zero, w, out)


def improved_derivative(w, lam, alpha: float = ALPHA, gamma: float = GAMMA, rate: float = RATE):
    w = np.asarray(w, dtype=float)
    safe, zero = _safe_lam(lam, w)
    u = np.abs(w) / safe
    with np.errstate(over="ignore", under="ignore"):
        upper = 1.0 - 2.0 * u * np.log(gamma) / (1.0 + alpha) * gamma ** (u * u - 1.0)
        lower = alpha / (1.0 + alpha) * rate * np.exp(rate * (u - 1.0))
    return np.where(zero, 1.0, np.where(u >= 1.0, upper, lower))


@dataclass(frozen=True)
class Threshold:
    """A named threshold function with its derivative, parameters bound."""

    name: str
    apply: Callable
    derivative: Callable

    def __call__(self, w, lam):
        return self.apply(w, lam)


THRESHOLD_NAMES = ("hard", "soft", "improved")


def get_threshold(name: str, alpha: float = ALPHA, gamma: float = GAMMA) -> Threshold:
    """The threshold function called ``name`` (hard, soft or improved with ``alpha``, ``gamma``)."""
    if name == "hard":
        return Threshold("hard", hard, hard_derivative)
    if name == "soft":
        return Threshold("soft", soft, soft_derivative)
    if name == "improved":
        improved(np.zeros(1), 1.0, alpha, gamma)  # validates alpha and gamma now
        return Threshold(
            "improved",
            lambda w, lam: improved(w, lam, alpha, gamma),
            lambda w, lam: improved_derivative(w, lam, alpha, gamma),
        )
    raise ValueError(f"unknown threshold function {name!r}: choose one of {list(THRESHOLD_NAMES)}")


def mad_sigma(detail, axis: int = -1):
    """Noise standard deviation from the median absolute value of (finest) detail coefficients."""
    return np.median(np.abs(np.asarray(detail, dtype=float)), axis=axis) / MAD_TO_SIGMA


def universal_threshold(sigma, n: int):
    """The universal threshold lambda = sigma * sqrt(2 ln N) (Donoho & Johnstone 1994; paper Eq. 3)."""
    if n < 2:
        raise ValueError(f"universal threshold needs at least 2 samples, got N={n}")
    return np.asarray(sigma, dtype=float) * np.sqrt(2.0 * np.log(n))
