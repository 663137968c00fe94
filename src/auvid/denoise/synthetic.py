"""Zigzag-like test signals with a known truth, for tests and the benchmark (no simulator needed).

A rudder that switches sign like a zigzag test drives first- and second-order lags: sway and heave
velocities that ramp towards alternating plateaus, and a surge velocity that dips while turning.
"""

from __future__ import annotations

import numpy as np


def zigzag_channels(n: int = 4000, dt: float = 0.04, period_s: float = 30.0,
                    noise: tuple[float, float, float] = (0.02, 0.01, 0.005),
                    seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(noisy, truth)``, each ``(3, n)``: rows u, v, w in m/s with white Gaussian noise ``noise``."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    phase = rng.uniform(0, period_s)
    rudder = np.sign(np.sin(2 * np.pi * (t + phase) / period_s))
    tau = 3.0
    v = np.zeros(n)
    a = np.zeros(n)
    for i in range(1, n):  # first-order lags: a rudder step is a kink in velocity, as in the tests
        a[i] = a[i - 1] + dt / tau * (rudder[i - 1] - a[i - 1])
        v[i] = v[i - 1] + dt / (0.5 * tau) * (rudder[i - 1] - v[i - 1])
    v *= 0.25
    u = 1.5 - 2.0 * v**2 - 0.05 * np.abs(a)
    w = 0.03 * np.sin(2 * np.pi * t / (2.3 * period_s)) + 0.02 * v
    truth = np.stack([u, v, w])
    noisy = truth + np.asarray(noise, float)[:, None] * rng.standard_normal((3, n))
    return noisy, truth
