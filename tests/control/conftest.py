"""A tiny kinematic AUV for the control tests: constant surge, first-order yaw and pitch rates."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.vehicle.kinematics import eta_dot
from auvid.vehicle.plant import PlantDiverged


class ToyPlant:
    """r' = (k_r delta1 - r) / T, q' = (k_q delta2 - q) / T at constant surge ``speed``.

    Batched ((B, 12) states) when ``batched``; ``diverge_above`` (m/s of current) makes the plant
    raise ``PlantDiverged`` after ``diverge_after_s`` for members in a stronger current.
    """

    def __init__(self, dt=0.2, speed=1.5, k_r=0.5, k_q=0.5, tau=1.0, batched=True,
                 diverge_above=None, diverge_after_s=5.0):
        self.dt, self.speed, self.k_r, self.k_q, self.tau = dt, speed, k_r, k_q, tau
        self.batched = batched
        self.diverge_above, self.diverge_after_s = diverge_above, diverge_after_s
        self.current_ned = np.zeros(3)
        self.calls = 0
        self.diverged_rows: list[int] = []

    def reset(self, state, rudders=None):
        self.state = np.atleast_2d(np.asarray(state, dtype=float)).copy()
        self.state[:, 0] = self.speed
        self.t = 0.0

    def step(self, rudders):
        rud = np.atleast_2d(np.asarray(rudders, dtype=float))
        s = self.state.copy()
        current = np.broadcast_to(np.asarray(self.current_ned, dtype=float), (len(s), 3))
        self.calls += 1
        if self.diverge_above is not None and self.t + self.dt > self.diverge_after_s:
            fast = np.linalg.norm(current, axis=1) > self.diverge_above
            if fast.any():  # refused before the step, as the identified ensemble does
                self.diverged_rows = [int(i) for i in np.flatnonzero(fast)]
                raise PlantDiverged(f"toy plant left its envelope at t = {self.t + self.dt:.1f} s")
        s[:, 5] += self.dt * (self.k_r * rud[:, 0] - s[:, 5]) / self.tau
        s[:, 4] += self.dt * (self.k_q * rud[:, 1] - s[:, 4]) / self.tau
        s[:, 6:] += self.dt * eta_dot(s[:, 6:], s[:, :6], current)
        self.state = s
        self.t += self.dt
        return s.copy() if self.batched else s[0].copy()

    def keep(self, rows):
        """Go on with these batch rows only."""
        self.state = self.state[list(rows)]
        if np.ndim(self.current_ned) == 2:
            self.current_ned = self.current_ned[list(rows)]


class PlainToyPlant(ToyPlant):
    """The toy plant without ``keep``: it cannot drop a batch row."""

    keep = None


@pytest.fixture
def toy_plant():
    return ToyPlant


@pytest.fixture
def plain_toy_plant():
    return PlainToyPlant
