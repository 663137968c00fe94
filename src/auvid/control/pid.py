"""PID autopilots for heading (vertical rudder delta1) and pitch (horizontal rudder delta2), Eq. 32.

``delta = s (K_p e + K_i int e dt + K_d de/dt)`` (Eq. 32) with ``e`` the wrapped angle error
(desired minus measured) and ``s = +-1`` the actuator sign: the sign of the rudder deflection that
*increases* the controlled angle on this vehicle (probed on the plant, see
``auvid.control.following.probe_rudder_signs``). The derivative acts on the measurement
(``de/dt = -d(angle)/dt`` from the body rates), so a waypoint switch, which steps the desired angle,
gives no derivative kick.

The command is saturated and rate limited as the real fins are; the integral does not wind up while
the fins are at a limit: either conditional integration ("clamp": the integral is frozen when it
would push further into the limit) or back-calculation (the integral is bled by the difference
between applied and unsaturated command over a tracking time T_t; Astrom & Hagglund, "Advanced PID
Control", 2006, Sec. 3.5). Batched: errors are ``(B,)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvid.settings import NonNegativeFloat, settings
from auvid.vehicle.kinematics import wrap_angle

ANTI_WINDUP = ("clamp", "back-calculation", "none")


@settings
class PIDGains:
    kp: NonNegativeFloat
    ki: NonNegativeFloat
    kd: NonNegativeFloat


@dataclass(frozen=True)
class FinLimits:
    max_angle_rad: float  # |delta| <= this
    max_rate_rad_s: float = np.inf  # |d delta / dt| <= this

    def __post_init__(self):
        if not self.max_angle_rad > 0 or not self.max_rate_rad_s > 0:
            raise ValueError(f"fin limits must be > 0: angle {self.max_angle_rad} rad, "
                             f"rate {self.max_rate_rad_s} rad/s")

    def apply(self, command: np.ndarray, previous: np.ndarray, dt: float) -> np.ndarray:
        """Saturate, then rate-limit from the previously applied deflection."""
        command = np.clip(command, -self.max_angle_rad, self.max_angle_rad)
        step = self.max_rate_rad_s * dt
        return np.clip(command, previous - step, previous + step)


class PID:
    """One batched PID loop from angle error to fin deflection (Eq. 32) with anti-windup."""

    def __init__(self, gains: PIDGains, limits: FinLimits, dt: float, batch: int = 1,
                 sign: float = 1.0, anti_windup: str = "clamp", tracking_time_s: float | None = None):
        if anti_windup not in ANTI_WINDUP:
            raise ValueError(f"anti_windup must be one of {ANTI_WINDUP}, got {anti_windup!r}")
        if sign not in (1, -1, 1.0, -1.0):
            raise ValueError(f"actuator sign must be +1 or -1, got {sign}")
        if not dt > 0:
            raise ValueError(f"PID time step must be > 0, got {dt}")
        self.gains, self.limits, self.dt = gains, limits, float(dt)
        self.batch, self.sign, self.anti_windup = int(batch), float(sign), anti_windup
        if tracking_time_s is None and gains.ki > 0:
            # Astrom & Hagglund's rule of thumb: T_t = sqrt(T_i T_d), or T_i without D action
            ti = gains.kp / gains.ki if gains.kp > 0 else 1.0
            tracking_time_s = np.sqrt(ti * gains.kd / gains.kp) if gains.kd > 0 and gains.kp > 0 else ti
        self.tracking_time_s = tracking_time_s
        self.reset()

    def reset(self, applied: np.ndarray | None = None) -> None:
        self.integral = np.zeros(self.batch)
        self.applied = np.zeros(self.batch) if applied is None else np.broadcast_to(
            np.asarray(applied, dtype=float), (self.batch,)).copy()

    def step(self, error, error_rate) -> np.ndarray:
        """Fin command for errors ``(B,)`` (wrapped here) and their rates; returns ``(B,)`` rad."""
        g = self.gains
        e = wrap_angle(np.asarray(error, dtype=float))
        e_rate = np.asarray(error_rate, dtype=float)
        unsat = self.sign * (g.kp * e + g.ki * self.integral + g.kd * e_rate)  # Eq. 32
        applied = self.limits.apply(unsat, self.applied, self.dt)
        if g.ki > 0:
            if self.anti_windup == "clamp":
                # freeze the integral where the limit is active and the error drives further into it
                limited = applied != unsat
                pushing = np.sign(self.sign * e) == np.sign(unsat - applied)
                self.integral = self.integral + np.where(limited & pushing, 0.0, e * self.dt)
            elif self.anti_windup == "back-calculation":
                bleed = self.sign * (applied - unsat) / (g.ki * self.tracking_time_s)
                self.integral = self.integral + self.dt * (e + bleed)
            else:
                self.integral = self.integral + e * self.dt
        self.applied = applied
        return applied
