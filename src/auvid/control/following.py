"""Plant-agnostic path following: LOS guidance + two PID autopilots closing the loop on any ``Plant``.

The loop steps the plant at its own ``dt``; the ocean current enters only through
``plant.current_ned`` (the plants add it to the position rate, ``eta_dot = J(eta) nu + [V_c; 0]``).
Several currents are run as one batch when the plant steps ``(B, 12)`` states (``plant.batched``
true); otherwise one after the other on the same plant. A run ends at the goal (inside the
acceptance radius of the last waypoint), when it passes the goal's end plane outside that radius
("missed"), at the time limit, or when the plant diverges (``PlantDiverged``, a non-finite state, or
an attitude near the Euler singularity): then the run is flagged "diverged" with the plant's message,
and what was simulated up to that point is kept.

Current direction: ``current_vector(speed_kn, direction_deg, convention)``; ``convention="from"``
(the direction the current comes from, as a wind is given) or ``"towards"`` (the oceanographic
"set", the direction it flows to). North = 0 deg, east = 90 deg.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvid.control.los import LOSGuidance, LOSParams, check_route, leg_angles
from auvid.control.pid import PID, FinLimits, PIDGains
from auvid.vehicle.plant import PlantDiverged

KNOT = 1852.0 / 3600.0  # m/s
STATUSES = ("reached", "missed", "time-limit", "diverged")
# Beyond this roll/pitch the Euler-angle kinematics are near singular: treat as divergence.
MAX_ATTITUDE_RAD = np.deg2rad(80.0)


def current_vector(speed_kn: float, direction_deg: float, convention: str = "from") -> np.ndarray:
    """NED current velocity (m/s, (3,)) of a horizontal current of ``speed_kn`` knots."""
    if convention not in {"from", "towards"}:
        raise ValueError(f"current direction convention must be 'from' or 'towards', got {convention!r}")
    if not np.isfinite(speed_kn) or speed_kn < 0:
        raise ValueError(f"current speed must be >= 0 kn, got {speed_kn}")
    towards = np.deg2rad(direction_deg + (180.0 if convention == "from" else 0.0))
    return speed_kn * KNOT * np.array([np.cos(towards), np.sin(towards), 0.0])


@dataclass(frozen=True)
class Autopilot:
    """Gains, fin limits and actuator signs of the heading (delta1) and pitch (delta2) loops
    (``follow.autopilot`` of conf/follow/, resolved by :func:`auvid.control.plants.autopilot`)."""

    heading: PIDGains
    pitch: PIDGains
    fins: FinLimits
    heading_sign: float  # sign of delta1 that increases psi (turns to starboard)
    pitch_sign: float  # sign of delta2 that increases theta (nose up)
    anti_windup: str
    tracking_time_s: float | None


@dataclass
class FollowRun:
    """One simulated run: time series (trimmed to its own end) and how it ended."""

    current_ned: np.ndarray
    t: np.ndarray  # (T,)
    states: np.ndarray  # (T, 12)
    rudders: np.ndarray  # (T, 2) applied at each t
    desired: np.ndarray  # (T, 2) psi_d, theta_d
    errors: np.ndarray  # (T, 3) e_x, e_y, e_z on the active leg
    leg: np.ndarray  # (T,)
    status: str = "time-limit"
    message: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    @property
    def t_end(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0

    def summary(self) -> dict:
        """RMS and max |e_y|, |e_z|, time to goal, steady cross-track error, status."""
        e_y, e_z = self.errors[:, 1], self.errors[:, 2]
        return {
            "status": self.status,
            "reached": self.reached,
            "time_to_goal_s": self.t_end if self.reached else float("nan"),
            "t_end_s": self.t_end,
            "rms_e_y_m": float(np.sqrt(np.mean(e_y**2))) if len(e_y) else float("nan"),
            "max_abs_e_y_m": float(np.max(np.abs(e_y))) if len(e_y) else float("nan"),
            "rms_e_z_m": float(np.sqrt(np.mean(e_z**2))) if len(e_z) else float("nan"),
            "max_abs_e_z_m": float(np.max(np.abs(e_z))) if len(e_z) else float("nan"),
            "steady_e_y_m": steady_error(self.t, self.leg, e_y),
            "steady_e_z_m": steady_error(self.t, self.leg, e_z),
            "message": self.message,
        }

    def frame(self):
        """The time series as a DataFrame (schema column names + guidance columns)."""
        import pandas as pd

        from auvid.data.schema import STATE

        data = {"t": self.t}
        data |= {name: self.states[:, i] for i, name in enumerate(STATE)}
        data |= {"delta1": self.rudders[:, 0], "delta2": self.rudders[:, 1],
                 "psi_d": self.desired[:, 0], "theta_d": self.desired[:, 1],
                 "e_x": self.errors[:, 0], "e_y": self.errors[:, 1], "e_z": self.errors[:, 2],
                 "leg": self.leg}
        return pd.DataFrame(data)


def waypoint_misses(run: FollowRun, waypoints) -> np.ndarray:
    """Closest approach (m) of the run's track to each waypoint (the paper's errors at Table 9)."""
    wp = np.asarray(waypoints, dtype=float)
    pos = run.states[:, 6:9]
    if not len(pos):
        return np.full(len(wp), np.nan)
    return np.array([np.linalg.norm(pos - w, axis=1).min() for w in wp])


def steady_error(t: np.ndarray, leg: np.ndarray, error: np.ndarray) -> float:
    """Mean signed error over the second half of the leg the run spent longest on.

    The settled offset a current leaves (pure LOS) or removes (integral LOS); NaN for an empty run.
    """
    if len(t) < 2:
        return float("nan")
    legs, counts = np.unique(leg, return_counts=True)
    idx = np.flatnonzero(leg == legs[np.argmax(counts)])
    return float(np.mean(error[idx[len(idx) // 2:]]))


def euler_rates(states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``theta_dot`` and ``psi_dot`` from body rates (Fossen 2021, Eq. 2.29) for states (B, 12)."""
    q, r = states[:, 4], states[:, 5]
    phi, theta = states[:, 9], states[:, 10]
    theta_dot = q * np.cos(phi) - r * np.sin(phi)
    psi_dot = (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta)
    return theta_dot, psi_dot


def is_batched(plant) -> bool:
    return bool(getattr(plant, "batched", False))


def follow_route(plant, waypoints, state0, currents_ned, los: LOSParams, autopilot: Autopilot,
                 time_limit_s: float, on_second=None) -> list[FollowRun]:
    """Follow ``waypoints`` from ``state0`` ((12,) or (B, 12)) once per current ((B, 3) m/s NED).

    Batched plants run all currents at once. A member whose state the plant refuses (the rows it
    names in ``diverged_rows``) or that turns non-finite or near the Euler singularity stops there
    as "diverged"; the plant drops its row (``keep``) and the others go on in the same batch. A
    plant without ``keep`` stops every member still sailing. ``on_second(t_s, sailing)`` is told
    each simulated second the time reached and how many members still sail (progress).
    """
    wp = check_route(waypoints)
    currents = np.atleast_2d(np.asarray(currents_ned, dtype=float))
    states0 = np.broadcast_to(np.asarray(state0, dtype=float), (len(currents), 12)).copy()
    if not np.isfinite(states0).all():
        raise ValueError(f"initial state is not finite: {states0[0].tolist()}")
    if not time_limit_s > 0:
        raise ValueError(f"follow time limit must be > 0 s, got {time_limit_s}")
    def run_group(idx: np.ndarray) -> list[FollowRun]:
        if hasattr(plant, "select_rows"):  # a plant of several ensembles: which rows now
            plant.select_rows(idx)
        return _simulate(plant, wp, states0[idx], currents[idx], los, autopilot, time_limit_s,
                         on_second)

    if is_batched(plant):
        return run_group(np.arange(len(currents)))
    return [r for i in range(len(currents)) for r in run_group(np.array([i]))]


def _simulate(plant, wp, states0, currents, los, autopilot, time_limit_s,
              on_second=None) -> list[FollowRun]:
    batch = len(states0)
    batched = is_batched(plant)
    dt = float(plant.dt)
    n_max = int(np.ceil(time_limit_s / dt))
    guidance = LOSGuidance(wp, los, batch)
    heading = PID(autopilot.heading, autopilot.fins, dt, batch, autopilot.heading_sign,
                  autopilot.anti_windup, autopilot.tracking_time_s)
    pitch = PID(autopilot.pitch, autopilot.fins, dt, batch, autopilot.pitch_sign,
                autopilot.anti_windup, autopilot.tracking_time_s)

    plant.current_ned = currents.copy() if batched else currents[0].copy()
    plant.reset(states0.copy() if batched else states0[0].copy(), None)
    state = states0.copy()
    rec_state = np.full((n_max + 1, batch, 12), np.nan)
    rec_rud = np.full((n_max + 1, batch, 2), np.nan)
    rec_des = np.full((n_max + 1, batch, 2), np.nan)
    rec_err = np.full((n_max + 1, batch, 3), np.nan)
    rec_leg = np.zeros((n_max + 1, batch), dtype=int)
    end = np.full(batch, n_max)  # last recorded index per member
    status = np.array(["time-limit"] * batch, dtype=object)
    message = [""] * batch
    active = np.ones(batch, dtype=bool)
    alive = np.arange(batch)  # row i of the plant's batch is member alive[i]
    per_second = max(1, int(round(1.0 / dt)))

    def stop(members, k: int, why: str) -> None:
        for i in members:
            if active[i]:
                active[i], end[i], status[i] = False, k, "diverged"
                message[i] = f"plant diverged after {k * dt:.1f} s: {why}"

    def drop(rows, k: int, why: str) -> bool:
        """Members of plant ``rows`` stop as diverged (those still sailing); the plant goes on
        with the other rows. False when no member is left to step."""
        nonlocal alive
        rows = sorted(set(int(r) for r in rows))
        stop(alive[rows], k, why)
        rest = np.setdiff1d(np.arange(len(alive)), rows)
        if not active[alive[rest]].any():
            return False
        if not callable(getattr(plant, "keep", None)):
            stop(alive[rest], k, f"another member of the batch diverged ({why})")
            return False
        plant.keep(rest)
        alive = alive[rest]
        return True

    for k in range(n_max + 1):
        out = guidance.update(state[:, 6:9], dt)
        theta_dot, psi_dot = euler_rates(state)
        d1 = heading.step(out.psi_d - state[:, 11], -psi_dot)
        d2 = pitch.step(out.theta_d - state[:, 10], -theta_dot)
        rec_state[k], rec_err[k], rec_leg[k] = state, out.errors, out.leg
        rec_rud[k] = np.stack([d1, d2], axis=1)
        rec_des[k] = np.stack([out.psi_d, out.theta_d], axis=1)
        for i in np.flatnonzero(active & (out.reached | out.missed)):
            active[i], end[i] = False, k
            status[i] = "reached" if out.reached[i] else "missed"
            message[i] = (f"reached the last waypoint at t = {k * dt:.1f} s" if out.reached[i] else
                          f"passed the goal's end plane {out.distance_to_goal[i]:.1f} m from it "
                          f"(acceptance radius {los.acceptance_radius_m} m) at t = {k * dt:.1f} s")
        if not active.any() or k == n_max:
            break
        if on_second is not None and k % per_second == 0:
            on_second(k * dt, int(active.sum()))
        go_on = True
        while go_on:
            rudders = rec_rud[k][alive]
            try:
                new = plant.step(rudders if batched else rudders[0])
            except PlantDiverged as exc:  # the plant refused these rows before stepping
                rows = getattr(plant, "diverged_rows", None) or range(len(alive))
                go_on = drop(rows, k, str(exc))
                continue
            new = np.asarray(new, dtype=float).reshape(len(alive), 12)
            bad = ~np.isfinite(new).all(axis=1) | (np.abs(new[:, 9:11]) > MAX_ATTITUDE_RAD).any(axis=1)
            state[alive[~bad]] = new[~bad]
            if bad.any():  # the step is done for the others: drop these rows and go on
                i = int(np.flatnonzero(bad)[0])
                go_on = drop(np.flatnonzero(bad), k, "state left the plant's valid range at t = "
                             f"{(k + 1) * dt:.2f} s: {np.round(new[i], 3).tolist()}")
            break
        if not go_on:
            break
    for i in np.flatnonzero(active):
        message[i] = f"time limit {time_limit_s:.0f} s reached, {out.distance_to_goal[i]:.1f} m from the goal"
    t = np.arange(n_max + 1) * dt
    return [FollowRun(currents[i].copy(), t[:end[i] + 1], rec_state[:end[i] + 1, i],
                      rec_rud[:end[i] + 1, i], rec_des[:end[i] + 1, i], rec_err[:end[i] + 1, i],
                      rec_leg[:end[i] + 1, i], str(status[i]), message[i]) for i in range(batch)]


def probe_rudder_signs(plant, state0, deflection_rad: float = np.deg2rad(10.0),
                       seconds: float = 3.0) -> tuple[float, float]:
    """Signs of delta1 that raise the heading and of delta2 that raise the pitch, measured.

    Steps the plant (no current) with +deflection on one fin and zero on the other; the change of
    psi (resp. theta) gives the sign. Raises ``RuntimeError`` when a fin has no visible effect.
    """
    signs = []
    for fin, angle in ((0, 11), (1, 10)):
        rudders = np.zeros(2)
        rudders[fin] = deflection_rad
        final = hold_states(plant, state0, rudders, seconds)[-1]
        change = float(final[..., angle].ravel()[0] - np.asarray(state0)[angle])
        if not abs(change) > 1e-4:
            raise RuntimeError(f"fin delta{fin + 1} changed {'psi' if fin == 0 else 'theta'} by "
                               f"{change:.2e} rad in {seconds} s: cannot tell its sign")
        signs.append(float(np.sign(change)))
    return signs[0], signs[1]


def measure_turning_radius(plant, state0, rudder_rad: float, seconds: float = 60.0) -> float:
    """Steady turning radius U / |r| at a constant vertical-rudder deflection (no current)."""
    states = hold_states(plant, state0, np.array([rudder_rad, 0.0]), seconds)
    steady = states[2 * len(states) // 3:]
    r = abs(float(np.mean(steady[:, 5])))
    if not r > 1e-6:
        raise RuntimeError(f"no steady turn at rudder {np.rad2deg(rudder_rad):.1f} deg: yaw rate {r:.2e}")
    return float(np.mean(np.hypot(steady[:, 0], steady[:, 1]))) / r


def measure_glide_angles(plant, state0, stern_plane_rad: float, pitch_sign: float,
                         seconds: float = 20.0) -> tuple[float, float]:
    """Steepest steady dive and climb (deg, both >= 0) at full stern plane (no current).

    Holds ``delta2 = -+pitch_sign * stern_plane_rad`` (nose down, then nose up) for ``seconds`` and
    takes the flight-path angle atan2(dz, horizontal distance) over the last third of the hold: the
    angle the plant's own kinematics reach (pitch less the angle of attack a heave velocity adds),
    which is what a descending or climbing leg needs. ``PlantDiverged`` propagates.
    """
    angles = []
    for direction in (-1.0, 1.0):  # -1: nose down (dive), +1: nose up (climb)
        rudders = np.array([0.0, direction * pitch_sign * stern_plane_rad])
        track = hold_states(plant, state0, rudders, seconds)[:, 6:9]
        d = track[-1] - track[2 * len(track) // 3]
        angles.append(float(np.rad2deg(np.arctan2(-direction * d[2], np.hypot(d[0], d[1])))))
    return angles[0], angles[1]


def hold_states(plant, state0, rudders: np.ndarray, seconds: float) -> np.ndarray:
    """(n, 12) states after each of the n = ceil(seconds / dt) steps with ``rudders`` (2,) held
    from ``state0`` (12,), no current: the open-loop response the measurements above read."""
    plant.current_ned = _shape(plant, np.zeros(3))
    plant.reset(_shape(plant, np.asarray(state0, dtype=float).reshape(12).copy()), None)
    return np.stack([np.asarray(plant.step(_shape(plant, rudders)), dtype=float).reshape(-1)
                     for _ in range(int(np.ceil(seconds / float(plant.dt))))])


def _shape(plant, x: np.ndarray) -> np.ndarray:
    return x[None] if is_batched(plant) else x


def route_feasibility(waypoints, turning_radius_m: float | None, depth_limits_m: tuple[float, float],
                      max_pitch_deg: float, glide_deg: tuple[float, float] | None = None,
                      ) -> list[str]:
    """Problems that make a route unfollowable for this vehicle (empty list: none found).

    * a turn tighter than the turning circle: at an interior waypoint with turn angle chi the
      largest arc tangent to both legs within the shorter leg has radius L_min / tan(chi / 2);
      below the vehicle's turning radius the vehicle cannot make the corner;
    * a waypoint shallower or deeper than the vehicle's depth limits;
    * a leg steeper than the largest commanded pitch;
    * with ``glide_deg`` = (steepest dive, steepest climb) (``measure_glide_angles``): a leg that
      descends or climbs more steeply than the vehicle can at full stern plane.
    """
    wp = check_route(waypoints)
    problems = []
    lo, hi = depth_limits_m
    for i, z in enumerate(wp[:, 2]):
        if z < lo or z > hi:
            problems.append(f"waypoint {i} depth {z:.1f} m is outside the vehicle's depth limits "
                            f"[{lo:g}, {hi:g}] m")
    alpha, gamma = leg_angles(wp[:-1], wp[1:])
    for i, g in enumerate(gamma):
        if abs(np.rad2deg(g)) > max_pitch_deg:
            problems.append(f"leg {i} ({i}->{i + 1}) climbs/dives at {np.rad2deg(g):.1f} deg, steeper "
                            f"than the pitch limit {max_pitch_deg:g} deg")
        elif glide_deg is not None:
            dive, climb = glide_deg
            steepest, verb = (climb, "climbs") if g > 0 else (dive, "dives")
            if abs(np.rad2deg(g)) > steepest:
                problems.append(f"leg {i} ({i}->{i + 1}) {verb} at {abs(np.rad2deg(g)):.1f} deg, steeper "
                                f"than the vehicle's steepest steady {verb[:-1]} of {steepest:.1f} "
                                "deg at full stern plane")
    if turning_radius_m:
        length = np.linalg.norm(np.diff(wp[:, :2], axis=0), axis=1)
        for i in range(1, len(wp) - 1):
            chi = abs(float(np.angle(np.exp(1j * (alpha[i] - alpha[i - 1])))))
            if chi < np.deg2rad(1.0) or min(length[i - 1], length[i]) < 1e-9:
                continue
            fit = min(length[i - 1], length[i]) / np.tan(chi / 2)
            if fit < turning_radius_m:
                problems.append(f"turn of {np.rad2deg(chi):.0f} deg at waypoint {i} fits a radius of "
                                f"{fit:.1f} m only, tighter than the turning radius "
                                f"{turning_radius_m:.1f} m")
    return problems
