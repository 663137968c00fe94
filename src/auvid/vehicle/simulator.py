"""Fixed-step simulation of the Fossen model: fin servo, RK4 sub-steps, output at the test rate.

``integrate`` runs a batch of vehicles under a command law evaluated at every sub-step (so a zigzag
reverses the rudder within one sub-step of the check angle); ``PhysicsPlant`` is the same machinery
behind the ``auvid.vehicle.plant.Plant`` interface for path following.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from auvid.vehicle.model import FossenModel
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.plant import PlantDiverged
from auvid.vehicle.settings import CampaignSettings

# A command law: (t, state (B,12), fins_actual (B,2)) -> commanded fins (B,2) in rad.
CommandLaw = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


def substeps(dt_out: float, max_step: float) -> tuple[int, float]:
    """Number of RK4 steps per output sample and their length (<= max_step)."""
    if not (dt_out > 0 and max_step > 0):
        raise ValueError(f"time steps must be positive (output {dt_out}, integration {max_step})")
    n = max(1, int(np.ceil(dt_out / max_step - 1e-9)))
    return n, dt_out / n


def servo(actual: np.ndarray, commanded: np.ndarray, rate: float, limit: float, h: float) -> np.ndarray:
    """Fin servo over one step h: saturation of the command, then a rate limit on the motion."""
    target = np.clip(commanded, -limit, limit)
    return actual + np.clip(target - actual, -rate * h, rate * h)


@dataclass
class Trajectory:
    """Samples at the output rate: t (N,), states (B,N,12), fins actual (B,N,2), commands (B,N,2)."""

    t: np.ndarray
    states: np.ndarray
    fins: np.ndarray
    commands: np.ndarray


def integrate(model: FossenModel, x0: np.ndarray, law: CommandLaw, duration: float, dt_out: float,
              max_step: float, rate: float, limit: float, fins0: np.ndarray | None = None,
              done: Callable[[float, np.ndarray], np.ndarray] | None = None) -> Trajectory:
    """Simulate a batch from ``x0 (B,12)`` for ``duration`` seconds (or until ``done(t, ...)`` is all
    true, checked at each output sample), recording every ``dt_out``."""
    x = np.array(x0, dtype=float, ndmin=2)
    batch = x.shape[0]
    fins = np.zeros((batch, 2)) if fins0 is None else np.array(fins0, dtype=float, ndmin=2).copy()
    n_sub, h = substeps(dt_out, max_step)
    n_out = int(round(duration / dt_out)) + 1
    states = np.empty((batch, n_out, 12))
    fin_log = np.empty((batch, n_out, 2))
    cmd_log = np.empty((batch, n_out, 2))
    t = 0.0
    cmd = law(t, x, fins)
    states[:, 0], fin_log[:, 0], cmd_log[:, 0] = x, fins, cmd
    last = n_out
    for k in range(1, n_out):
        for _ in range(n_sub):
            cmd = law(t, x, fins)
            fins = servo(fins, cmd, rate, limit, h)
            x = model.rk4_step(x, fins, h)
            t += h
        if not np.all(np.isfinite(x)):
            raise PlantDiverged(f"simulation diverged at t = {t:.2f} s (NaN/inf state)")
        states[:, k], fin_log[:, k], cmd_log[:, k] = x, fins, cmd
        if done is not None and np.all(done(t, x)):
            last = k + 1
            break
    t_out = np.arange(last) * dt_out
    return Trajectory(t_out, states[:, :last], fin_log[:, :last], cmd_log[:, :last])


def constant_law(commands) -> CommandLaw:
    commands = np.asarray(commands, dtype=float)
    return lambda t, x, fins: np.broadcast_to(commands, fins.shape)


def trim_state(model: FossenModel, depth_m: float = 0.0, settle_s: float = 30.0,
               max_step: float = 0.04) -> np.ndarray:
    """Steady straight run with the fins at zero (u, heel from propeller torque, ...): the state the
    manoeuvres start from, moved to the origin at ``depth_m`` with heading 0."""
    cache = model.__dict__.setdefault("_trim_cache", {})
    key = (max_step, settle_s, tuple(np.ravel(model.current_ned)))
    state = cache.get(key)
    if state is None:
        x0 = np.zeros(12)
        x0[0] = model.params.cruise_speed_mps
        x0[9] = model.static_heel(x0[0])  # start near the propeller-torque heel: a short settle
        traj = integrate(model, x0, constant_law([0.0, 0.0]), settle_s, 1.0, max_step,
                         rate=1.0, limit=1.0)
        state = traj.states[0, -1].copy()
        cache[key] = state
    out = state.copy()
    out[6:9] = [0.0, 0.0, depth_m]
    out[11] = 0.0
    return out



class PhysicsPlant:
    """The physics simulator as a ``Plant``: fixed output step ``dt``, fins through the servo.

    ``reset`` accepts a 12-state or a batch (B,12); ``step`` then takes (2,) or (B,2) commands and
    returns states of the same shape. ``current_ned`` (m/s) may be (3,) or (B,3). ``time_scale``
    scales the fin rate (:meth:`VehicleParams.rudder_rate_rad_s`), ``settle_s`` is the straight run
    of :meth:`trim_state`. :meth:`from_settings` takes them from the campaign settings.
    """

    def __init__(self, params: VehicleParams, *, dt: float, max_step: float, time_scale: float,
                 settle_s: float, current_ned=None, n_rps: float | None = None):
        self.params = params
        self.settle_s = float(settle_s)
        self.model = FossenModel(params, n_rps=n_rps)
        self.dt = float(dt)
        self.n_sub, self.h = substeps(self.dt, max_step)
        self.rate = params.rudder_rate_rad_s(time_scale)
        self.limit = params.rudder_max_rad
        self.current_ned = np.zeros(3) if current_ned is None else np.asarray(current_ned, float)
        self._x: np.ndarray | None = None
        self._fins: np.ndarray | None = None
        self._single = True
        self.diverged_rows: list[int] = []  # batch rows that went NaN/inf (last raise)

    @classmethod
    def from_settings(cls, params: VehicleParams, campaign: CampaignSettings,
                      max_step_s: float | None = None, n_rps: float | None = None,
                      current_ned=None) -> PhysicsPlant:
        """The plant of the manoeuvring tests: output step 1 / ``maneuvers.sample_rate_hz``, RK4 step
        ``max_step_s`` (None: ``simulate.max_step_s``), fin rate scaled by the manoeuvres'
        time-scaling rule, propeller ``n_rps`` (None: trimmed to the cruise speed)."""
        return cls(params, dt=1.0 / campaign.sample_rate_hz,
                   max_step=campaign.max_step_s if max_step_s is None else float(max_step_s),
                   time_scale=campaign.time_scale(params), settle_s=campaign.settle_s,
                   current_ned=current_ned, n_rps=n_rps)

    @property
    def current_ned(self) -> np.ndarray:
        return self.model.current_ned

    @current_ned.setter
    def current_ned(self, value) -> None:
        self.model.current_ned = np.asarray(value, dtype=float)

    @property
    def fins(self) -> np.ndarray:
        """Actual fin angles (after saturation and rate limit), same batch shape as the state."""
        return self._fins[0] if self._single else self._fins

    def trim_state(self, depth_m: float) -> np.ndarray:
        """The trimmed straight run (no current, fins at zero) at ``depth_m``, heading 0."""
        current, self.model.current_ned = self.model.current_ned, np.zeros(3)
        try:
            return trim_state(self.model, depth_m, self.settle_s, max_step=self.h)
        finally:
            self.model.current_ned = current

    def reset(self, state: np.ndarray, rudders: np.ndarray | None = None) -> None:
        state = np.asarray(state, dtype=float)
        if state.shape[-1] != 12 or state.ndim > 2:
            raise ValueError(f"PhysicsPlant.reset: state must be (12,) or (B,12), got {state.shape}")
        self._single = state.ndim == 1
        self._x = np.array(state, ndmin=2, copy=True)
        fins = np.zeros((self._x.shape[0], 2)) if rudders is None else np.asarray(rudders, float)
        self._fins = np.clip(np.broadcast_to(fins, (self._x.shape[0], 2)).copy(),
                             -self.limit, self.limit)

    def step(self, rudders: np.ndarray) -> np.ndarray:
        if self._x is None:
            raise RuntimeError("PhysicsPlant.step called before reset")
        cmd = np.broadcast_to(np.asarray(rudders, dtype=float), self._fins.shape)
        x, fins = self._x, self._fins
        for _ in range(self.n_sub):
            fins = servo(fins, cmd, self.rate, self.limit, self.h)
            x = self.model.rk4_step(x, fins, self.h)
        if not np.all(np.isfinite(x)):  # raised before the step is committed
            self.diverged_rows = [int(i) for i in np.flatnonzero(~np.isfinite(x).all(axis=1))]
            raise PlantDiverged(f"PhysicsPlant: state became NaN/inf (batch {self.diverged_rows[0]})")
        self._x, self._fins = x, fins
        return x[0].copy() if self._single else x.copy()

    def keep(self, rows) -> None:
        """Go on with only these batch rows (e.g. after some of them diverged)."""
        rows = list(rows)
        self._x, self._fins = self._x[rows], self._fins[rows]
        if np.ndim(self.current_ned) == 2:  # one current per row
            self.current_ned = self.current_ned[rows]
