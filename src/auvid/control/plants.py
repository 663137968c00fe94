"""The plants that sail a route, the state they start from and the autopilot fitted to them.

* ``physics_plant``: the Fossen simulator at the data's rate, fins through the servo of the
  manoeuvring tests (:meth:`auvid.vehicle.simulator.PhysicsPlant.from_settings`), batched;
* ``learned_members`` / ``learned_plant``: the identified ensembles of every sailing method and
  seed from ``paths.models`` as one batched plant (:func:`auvid.models.ensemble.load_ensembles`),
  a missing method skipped with the reason;
* ``initial_state``: the 12-state at the first waypoint;
* ``autopilot``: the configured gains with fin limits and actuator signs resolved on the physics
  plant.

The stage and the benchmarks (``benchmarks/follow.py``, ``experiments/step_response.py``) build
their plants here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auvid.control.following import Autopilot, probe_rudder_signs
from auvid.control.pid import FinLimits
from auvid.control.settings import AutopilotSettings, FollowSettings, InitialSettings
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.settings import CampaignSettings
from auvid.vehicle.simulator import PhysicsPlant


def physics_plant(vehicle: VehicleParams, campaign: CampaignSettings, follow: FollowSettings,
                  ) -> PhysicsPlant:
    """The physics plant of path following: ``follow.max_step_s`` (None: the campaign's RK4
    step) and ``follow.propeller_rps``; it steps (B, 12) states: all currents in one batch."""
    plant = PhysicsPlant.from_settings(vehicle, campaign, max_step_s=follow.max_step_s,
                                       n_rps=follow.propeller_rps)
    plant.batched = True
    return plant


def learned_members(follow: FollowSettings, models: str | Path, log=print) -> list[tuple]:
    """The identified ensembles that sail: ``(plant, method, seed)`` for the plant ``learned``
    (``follow.learned_method``) and ``learned-<method>`` of ``follow.compare_methods``, each on
    ``follow.seeds`` (None: every trained seed). A method without models is skipped with a note
    (an error with ``follow.require_learned`` for the learned method)."""
    if "learned" not in follow.plants:
        return []
    try:
        from auvid.models.ensemble import method_seeds, read_manifest

        meta = read_manifest(Path(models))
    except FileNotFoundError as exc:
        if follow.require_learned:
            raise FileNotFoundError(f"follow.require_learned is set but no learned plant: {exc}") from exc
        if "physics" not in follow.plants:
            raise FileNotFoundError(f"follow.plants {list(follow.plants)}: none of them is "
                                    f"available ({exc})") from exc
        log(f"[follow] learned plants skipped: {exc}")
        return []
    out = []
    for name, method in [("learned", follow.learned_method)] + [
            (f"learned-{m}", m) for m in follow.compare_methods]:
        if method not in meta["methods"]:
            why = f"{models}: method {method!r} was not trained (trained: {sorted(meta['methods'])})"
            if name == "learned" and follow.require_learned:
                raise FileNotFoundError(f"follow.require_learned is set but no learned plant: {why}")
            log(f"[follow] {name} plant skipped: {why}")
            continue
        trained = method_seeds(meta, method)
        seeds = list(follow.seeds) if follow.seeds is not None else trained
        missing = [s for s in seeds if s not in trained]
        if missing:
            raise FileNotFoundError(f"follow.seeds {missing}: {method} was trained on seeds {trained}")
        out += [(name, method, s) for s in seeds]
    if not out and "physics" not in follow.plants:
        raise FileNotFoundError(f"follow.plants {list(follow.plants)}: none of them is available "
                                f"under {models}")
    return out


def ensemble_plant(models: str | Path, method: str, num_threads: int, seed: int | None = None):
    """One identified ensemble (``method`` trained with ``seed``; default its first seed),
    batched, or ``(None, reason)`` when there is none."""
    import torch

    from auvid.models.ensemble import load_ensemble

    try:
        plant = load_ensemble(Path(models), method=method, seed=seed)
    except FileNotFoundError as exc:
        return None, str(exc)
    torch.set_num_threads(int(num_threads))
    plant.batched = True
    return plant, ""


def learned_plant(models: str | Path, members: list[tuple], num_threads: int,
                  propeller_rps: float | None = None):
    """One batched plant for several identified ensembles (``learned_members``' entries): row
    groups are set per sail (``predictor.set_groups``). Models that take the propeller speed n
    as an input sail at ``propeller_rps`` (the physics plant's), the controllers commanding the
    rudders only."""
    import torch

    from auvid.models.ensemble import load_ensembles

    torch.set_num_threads(int(num_threads))
    plant = load_ensembles(Path(models), [(m, s) for _, m, s in members])
    if "n" in plant.actuators:
        if propeller_rps is None:
            raise ValueError(f"follow: the models {plant.method} take the propeller speed n as an "
                             "input; give learned_plant the propeller_rps to sail at")
        plant.hold(n=float(propeller_rps))
    plant.batched = True
    return plant


def initial_state(initial: InitialSettings, waypoints: np.ndarray, physics: PhysicsPlant,
                  cruise_speed_mps: float) -> np.ndarray:
    """12-state at the first waypoint, heading along the first leg unless configured.

    Velocities: the physics plant's trimmed straight run (speed, propeller heel), or
    ``initial.velocity_ratio`` x cruise speed for [u, v, w] when given.
    """
    state = np.asarray(physics.trim_state(float(waypoints[0, 2])), dtype=float).copy()
    if initial.velocity_ratio is not None:
        ratio = np.asarray(initial.velocity_ratio, dtype=float)
        if not np.isfinite(ratio).all():
            raise ValueError(f"follow.initial.velocity_ratio must be 3 numbers [u v w], got {ratio}")
        state[:3] = ratio * float(cruise_speed_mps)
    state[6:9] = waypoints[0]
    if initial.heading_deg is None:
        d = waypoints[1] - waypoints[0]
        state[11] = np.arctan2(d[1], d[0])
    else:
        state[11] = np.deg2rad(float(initial.heading_deg))
    return state


def autopilot(settings: AutopilotSettings, vehicle: VehicleParams, physics: PhysicsPlant,
              state0: np.ndarray) -> Autopilot:
    """The configured PID gains with fin saturation (``max_deg``, None: the vehicle's), rate
    limit (None: the physics plant's servo) and actuator signs (``auto``: probed on ``physics``
    from ``state0``)."""
    max_fin = np.deg2rad(float(settings.max_deg if settings.max_deg is not None
                               else vehicle.actuators["max_deg"]))
    rate = (np.deg2rad(float(settings.rate_limit_deg_s)) if settings.rate_limit_deg_s is not None
            else float(physics.rate))
    signs = (probe_rudder_signs(physics, state0) if settings.signs == "auto"
             else tuple(float(s) for s in settings.signs))
    return Autopilot(heading=settings.heading, pitch=settings.pitch, fins=FinLimits(max_fin, rate),
                     heading_sign=signs[0], pitch_sign=signs[1], anti_windup=settings.anti_windup,
                     tracking_time_s=settings.tracking_time_s)
