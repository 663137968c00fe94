"""3D line-of-sight (LOS) guidance along a piecewise-straight route (Mei et al. 2024, Sec. 6.2.1).

Pure numpy, batched: every position array is ``(B, 3)`` (north, east, down in metres) and every
guidance state is one entry per batch member, so six current speeds are guided in one call.

Conventions (NED, z down = depth positive):

* leg azimuth ``alpha`` (Eq. 29) is the path-tangential angle in the horizontal plane, from north
  towards east; leg elevation ``gamma`` is the climb angle of the leg, positive when it rises
  (depth decreasing), so that a vehicle pitched by ``theta = gamma`` sails along it;
* along-, cross- and vertical-track errors ``(e_x, e_y, e_z)`` are the vehicle position relative to
  the leg start expressed in the leg frame (Eq. 30-31, extended to 3D by the elevation rotation):
  ``e_y > 0`` starboard of the path, ``e_z > 0`` below (deeper than) the path;
* desired heading ``psi_d = alpha - atan(e_y / Delta)`` and desired pitch
  ``theta_d = gamma + atan(e_z / Delta_v)`` (lookahead-based steering, Fossen 2021, Sec. 12.3).

Options: the enclosure ("circle of radius R_LOS", Figure 22 / Eq. 28) variant, whose lookahead is the
chord ``Delta = sqrt(R_LOS^2 - e_y^2)``; and integral LOS (Borhaug, Pavlov & Pettersen 2008,
"Integral LOS control for path following of underactuated marine surface vessels in the presence
of constant ocean currents", CDC 2008), which adds an integral of the cross-track error so that the
vehicle crabs into a current and the steady cross-track offset of pure LOS,
``e_y = Delta tan(asin(V_c sin(beta_c - alpha) / U))``, goes to zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from auvid.settings import NonNegativeFloat, PositiveFloat, settings
from auvid.vehicle.kinematics import wrap_angle


class RouteError(ValueError):
    """A route that cannot be followed (too few points, NaN, zero-length legs)."""


def check_route(waypoints, name: str = "route") -> np.ndarray:
    """Validate waypoints ``(N, 3)`` [north, east, down] and return them as a float array.

    Consecutive duplicates are dropped (a planner may repeat the start); fewer than two distinct
    points, NaN/inf, or a wrong shape raise ``RouteError`` naming ``name``.
    """
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != 3:
        raise RouteError(f"{name}: waypoints must be an (N, 3) array of x, y, z; got shape {wp.shape}")
    bad = np.flatnonzero(~np.isfinite(wp).all(axis=1))
    if bad.size:
        raise RouteError(f"{name}: waypoint {int(bad[0])} is not finite: {wp[bad[0]].tolist()}")
    keep = np.r_[True, np.linalg.norm(np.diff(wp, axis=0), axis=1) > 1e-9]
    wp = wp[keep]
    if len(wp) < 2:
        raise RouteError(f"{name}: needs at least two distinct waypoints, got {len(wp)}")
    return wp


def leg_angles(start, end) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth ``alpha`` (Eq. 29) and climb angle ``gamma`` of the legs ``start -> end`` (..., 3)."""
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    alpha = np.arctan2(d[..., 1], d[..., 0])  # Eq. 29
    gamma = np.arctan2(-d[..., 2], np.hypot(d[..., 0], d[..., 1]))  # climb: z decreases
    return alpha, gamma


def track_errors(position, start, alpha, gamma) -> np.ndarray:
    """``(e_x, e_y, e_z)`` of ``position`` relative to the leg through ``start`` (..., 3).

    Eq. 30-31: rotate ``p - p_i`` by the azimuth into the path frame (horizontal), then by the
    climb angle about the new y axis, so that e_x runs along the leg and e_z is normal to it in the
    vertical plane (positive below the path).
    """
    d = np.asarray(position, dtype=float) - np.asarray(start, dtype=float)
    ca, sa = np.cos(alpha), np.sin(alpha)
    cg, sg = np.cos(gamma), np.sin(gamma)
    h_along = ca * d[..., 0] + sa * d[..., 1]
    e_y = -sa * d[..., 0] + ca * d[..., 1]  # Eq. 31
    e_x = cg * h_along - sg * d[..., 2]
    e_z = sg * h_along + cg * d[..., 2]
    return np.stack([e_x, e_y, e_z], axis=-1)


@settings(key="follow.los")
class LOSParams:
    """Guidance parameters of Eq. 28-31, ``follow.los`` (each key explained in
    conf/follow/default.yaml); ``integral``: the guidance variant."""

    mode: Literal["lookahead", "enclosure"]
    lookahead_m: PositiveFloat
    lookahead_vertical_m: PositiveFloat | None
    radius_m: PositiveFloat
    acceptance_radius_m: PositiveFloat
    kappa: NonNegativeFloat
    reset_integral_on_switch: bool
    max_pitch_deg: PositiveFloat
    integral: bool = False  # integral LOS (Borhaug et al. 2008); set per guidance variant


@dataclass
class LOSOutput:
    psi_d: np.ndarray  # (B,) desired heading, rad
    theta_d: np.ndarray  # (B,) desired pitch, rad (positive nose up)
    errors: np.ndarray  # (B, 3) e_x, e_y, e_z on the active leg
    leg: np.ndarray  # (B,) active leg index (0 = first leg)
    reached: np.ndarray  # (B,) inside the acceptance radius of the last waypoint
    missed: np.ndarray  # (B,) passed the last leg's end plane outside the acceptance radius
    distance_to_goal: np.ndarray  # (B,)


class LOSGuidance:
    """Batched 3D LOS guidance with waypoint switching; call ``update`` once per time step."""

    def __init__(self, waypoints, params: LOSParams, batch: int = 1):
        self.waypoints = check_route(waypoints)
        self.params = params
        self.n_legs = len(self.waypoints) - 1
        self.alpha, self.gamma = leg_angles(self.waypoints[:-1], self.waypoints[1:])
        # leg length along its own direction (e_x at the leg's end)
        self.length = np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)
        self.batch = int(batch)
        self.reset()

    def reset(self) -> None:
        self.leg = np.zeros(self.batch, dtype=int)
        self.int_y = np.zeros(self.batch)  # ILOS integral states
        self.int_z = np.zeros(self.batch)

    def _switch(self, position: np.ndarray) -> None:
        """Advance the active leg while its end is inside the acceptance radius or behind us."""
        acc = self.params.acceptance_radius_m
        for _ in range(self.n_legs):
            not_last = self.leg < self.n_legs - 1
            if not not_last.any():
                return
            end = self.waypoints[self.leg + 1]
            near = np.linalg.norm(position - end, axis=1) <= acc
            e = track_errors(position, self.waypoints[self.leg], self.alpha[self.leg],
                             self.gamma[self.leg])
            passed = e[:, 0] >= self.length[self.leg]  # crossed the leg's end plane
            advance = not_last & (near | passed)
            if not advance.any():
                return
            self.leg = self.leg + advance
            if self.params.reset_integral_on_switch:
                self.int_y[advance] = 0.0
                self.int_z[advance] = 0.0

    def update(self, position, dt: float) -> LOSOutput:
        """Guidance for positions ``(B, 3)``; advances the ILOS integrals by ``dt``."""
        position = np.asarray(position, dtype=float).reshape(self.batch, 3)
        self._switch(position)
        p = self.params
        leg = self.leg
        alpha, gamma = self.alpha[leg], self.gamma[leg]
        errors = track_errors(position, self.waypoints[leg], alpha, gamma)
        e_y, e_z = errors[:, 1], errors[:, 2]
        delta_h = self._lookahead(e_y, p.lookahead_m)
        delta_v = self._lookahead(e_z, p.lookahead_vertical_m or p.lookahead_m)
        if p.integral:
            # Borhaug et al. (2008): psi_d = alpha - atan((e_y + sigma y_int) / Delta),
            # y_int' = Delta e_y / (Delta^2 + (e_y + sigma y_int)^2)
            y_aug = e_y + p.kappa * self.int_y
            z_aug = e_z + p.kappa * self.int_z
            self.int_y = self.int_y + dt * delta_h * e_y / (delta_h**2 + y_aug**2)
            self.int_z = self.int_z + dt * delta_v * e_z / (delta_v**2 + z_aug**2)
        else:
            y_aug, z_aug = e_y, e_z
        psi_d = wrap_angle(alpha - np.arctan2(y_aug, delta_h))
        max_pitch = np.deg2rad(p.max_pitch_deg)
        theta_d = np.clip(gamma + np.arctan2(z_aug, delta_v), -max_pitch, max_pitch)
        goal = self.waypoints[-1]
        dist = np.linalg.norm(position - goal, axis=1)
        last = leg == self.n_legs - 1
        reached = last & (dist <= p.acceptance_radius_m)
        missed = last & ~reached & (errors[:, 0] >= self.length[-1] + p.acceptance_radius_m)
        return LOSOutput(psi_d, theta_d, errors, leg.copy(), reached, missed, dist)

    def _lookahead(self, error: np.ndarray, delta: float) -> np.ndarray:
        """Delta of the lookahead law, or the chord of the R_LOS circle (Eq. 28, Figure 22)."""
        if self.params.mode == "lookahead":
            return np.full_like(error, delta)
        # Eq. 28: the LOS point is where the circle of radius R_LOS around the vehicle cuts the
        # path, ahead of the vehicle; its along-track distance from the vehicle's projection is
        # sqrt(R^2 - e^2). Far from the path (|e| >= R) there is no cut: steer at the lookahead
        # floor (nearly perpendicular to the path) until the circle reaches it.
        radius = self.params.radius_m
        floor = 0.1 * min(radius, delta)
        return np.sqrt(np.maximum(radius**2 - error**2, floor**2))


def steady_cross_track_error(lookahead_m: float, current_speed: float, current_towards_rad: float,
                             path_azimuth_rad: float, speed_through_water: float) -> float:
    """Pure-LOS steady cross-track offset on a straight leg in a constant current.

    With perfect heading tracking the ground velocity's cross-track component is
    ``U sin(psi - alpha) + V_c sin(beta_c - alpha)``; it vanishes at
    ``e_y = Delta tan(asin(V_c sin(beta_c - alpha) / U))`` (``beta_c``: direction the current
    flows towards). Needs ``|V_c sin(beta_c - alpha)| < U``.
    """
    ratio = current_speed * np.sin(current_towards_rad - path_azimuth_rad) / speed_through_water
    if abs(ratio) >= 1:
        raise ValueError(f"cross current {ratio * speed_through_water:.3f} m/s >= speed through "
                         f"water {speed_through_water:.3f} m/s: no steady state exists")
    return float(lookahead_m * np.tan(np.arcsin(ratio)))
