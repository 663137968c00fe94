"""Seeded sensor noise: white plus first-order Gauss-Markov (low-frequency, coloured) per channel.

The paper (Sec. 2, Eq. 1) models measured linear velocities as f(n) = x(n) + e(n) with the strongest
noise on u, v, w; the default settings (conf/simulate/default.yaml) follow that. The Gauss-Markov
part b_k+1 = a b_k + sqrt(1 - a^2) sigma w_k, a = exp(-dt/tau), is stationary with std sigma and
correlation time tau: the slow drift a DVL or an INS velocity estimate shows.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def gauss_markov(rng: np.random.Generator, n: int, sigma: float, tau_s: float, dt: float) -> np.ndarray:
    """A stationary first-order Gauss-Markov sequence of length n (std sigma, time constant tau)."""
    if sigma == 0 or n == 0:
        return np.zeros(n)
    if not tau_s > 0:
        raise ValueError(f"noise colored_tau_s must be positive, got {tau_s}")
    a = np.exp(-dt / tau_s)
    drive = rng.standard_normal(n) * sigma * np.sqrt(1.0 - a * a)
    drive[0] = rng.standard_normal() * sigma
    # b_k = a b_{k-1} + drive_k as a linear filter (scipy's lfilter runs it in C)
    from scipy.signal import lfilter

    return lfilter([1.0], [1.0, -a], drive)


def add_noise(columns: Mapping[str, np.ndarray], dt: float, white_std: Mapping[str, float],
              colored_std: Mapping[str, float], colored_tau_s: float,
              rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Noisy copies of the named columns; a channel missing from both std maps stays clean."""
    out = {}
    for name, clean in columns.items():
        clean = np.asarray(clean, dtype=float)
        white = float(white_std.get(name, 0.0))
        colored = float(colored_std.get(name, 0.0))
        if white < 0 or colored < 0:
            raise ValueError(f"noise std for {name!r} must be >= 0 (white {white}, colored {colored})")
        noisy = clean.copy()
        if white:
            noisy += rng.standard_normal(clean.size) * white
        if colored:
            noisy += gauss_markov(rng, clean.size, colored, colored_tau_s, dt)
        out[name] = noisy
    return out
