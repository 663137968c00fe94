"""The interface every simulated vehicle offers: the physics simulator and the identified ensemble.

A plant steps at a fixed rate ``dt`` from a 12-state ``[u v w p q r x y z phi theta psi]``
(``auvid.data.schema.STATE`` order) under commanded rudders ``[delta1, delta2]`` (rad). A constant
ocean current ``current_ned`` (m/s, north/east/down) enters the kinematics only:
eta_dot = J(eta) nu + [V_c; 0].  Path following and free-running evaluation program against this.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Plant(Protocol):
    dt: float
    current_ned: np.ndarray  # (3,) m/s

    def reset(self, state: np.ndarray, rudders: np.ndarray | None = None) -> None:
        """Start from a 12-state (and the rudders already applied, default zero)."""

    def step(self, rudders: np.ndarray) -> np.ndarray:
        """Advance one ``dt`` with commanded rudders (2,), return the new 12-state."""


class PlantDiverged(RuntimeError):
    """The plant's state left the envelope it is valid in (NaN, or outside the training data)."""
