"""The path-following study of paper Sec. 6.2: every plant and guidance variant along one route,
through every current, with the vehicle's limits checked first.

* ``check_limits``: depth and slope problems of the route (no simulation needed);
* ``prepare``: initial state, autopilot, turning radius and steepest glide on the physics plant,
  and the route problems they reveal (``follow.feasibility: error`` refuses such a route);
* ``sail``: :func:`auvid.control.following.follow_route` for each (plant, guidance variant), all
  currents in one batch, into a :class:`FollowStudy` that makes the result tables.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from auvid.control.following import (
    Autopilot,
    FollowRun,
    current_vector,
    follow_route,
    measure_glide_angles,
    measure_turning_radius,
    route_feasibility,
    waypoint_misses,
)
from auvid.control.plants import autopilot, initial_state
from auvid.control.route import Route, RouteInfeasible
from auvid.control.settings import GUIDANCE, FollowSettings
from auvid.vehicle.params import VehicleParams


def check_limits(route: Route, follow: FollowSettings, turning_radius_m: float | None = None,
                 glide_deg: tuple[float, float] | None = None, log=None) -> list[str]:
    """Route problems (:func:`route_feasibility`), each logged when ``log`` is given; raises
    ``RouteInfeasible`` with them all when ``follow.feasibility`` is ``error``."""
    problems = route_feasibility(route.waypoints, turning_radius_m, follow.depth_limits_m,
                                 follow.los.max_pitch_deg, glide_deg)
    for p in problems if log is not None else []:
        log(f"[follow] route problem: {p}")
    if problems and follow.feasibility == "error":
        raise RouteInfeasible(f"route {route.path} cannot be followed: " + "; ".join(problems))
    return problems


@dataclass
class Setup:
    """What every run starts from, and what the physics plant says about the route."""

    state0: np.ndarray  # (12,) at the first waypoint
    autopilot: Autopilot
    turning_radius_m: float
    glide_deg: tuple[float, float] | None  # steepest steady (dive, climb), None: not measured
    problems: list[str]  # route problems (empty: none found)
    time_limit_s: float
    nominal_s: float = 0.0  # the route's length at cruise speed: about how long a run takes

    def params(self) -> dict:
        """The numbers worth a tracking param."""
        signs = (self.autopilot.heading_sign, self.autopilot.pitch_sign)
        out = {"signs": str(signs), "turning_radius_m": round(self.turning_radius_m, 3),
               "route_problems": len(self.problems)}
        if self.glide_deg is not None:
            out |= {"glide_dive_deg": round(self.glide_deg[0], 2),
                    "glide_climb_deg": round(self.glide_deg[1], 2)}
        return out


def prepare(route: Route, follow: FollowSettings, vehicle: VehicleParams, physics,
            log=print) -> Setup:
    """Initial state and autopilot; turning radius and glide angles measured on ``physics``
    (unless ``follow.turning_radius_m`` / ``follow.glide_hold_s`` say otherwise); the route
    checked against them (refused with ``follow.feasibility: error``)."""
    wp = route.waypoints
    state0 = initial_state(follow.initial, wp, physics, vehicle.cruise_speed_mps)
    ap = autopilot(follow.autopilot, vehicle, physics, state0)
    max_fin = ap.fins.max_angle_rad
    turning_radius = (float(follow.turning_radius_m) if follow.turning_radius_m is not None else
                      measure_turning_radius(physics, state0, ap.heading_sign * max_fin, seconds=30.0))
    # the vehicle's steepest steady dive/climb, measured like the turning radius (physics plant)
    glide = (None if follow.glide_hold_s is None else
             measure_glide_angles(physics, state0, max_fin, ap.pitch_sign, float(follow.glide_hold_s)))
    log(f"[follow] route: {len(wp)} waypoints, {route.length_m:.0f} m; fin signs (heading, pitch) "
        f"= {(ap.heading_sign, ap.pitch_sign)}; turning radius {turning_radius:.1f} m"
        + ("" if glide is None else f"; steepest steady dive {glide[0]:.1f} deg, climb "
           f"{glide[1]:.1f} deg"))
    problems = check_limits(route, follow, turning_radius, glide, log)
    time_limit = (float(follow.time_limit_s) if follow.time_limit_s is not None else
                  float(follow.time_limit_factor) * route.length_m / vehicle.cruise_speed_mps + 60.0)
    nominal = min(route.length_m / vehicle.cruise_speed_mps, time_limit)
    return Setup(state0, ap, turning_radius, glide, problems, time_limit, nominal)


@dataclass
class FollowStudy:
    """Every run of the study: ``runs[(plant, guidance, seed)]`` is one :class:`FollowRun` per
    current (seed None for the physics plant)."""

    route: Route
    follow: FollowSettings
    setup: Setup
    runs: dict[tuple[str, str, int | None], list[FollowRun]] = field(default_factory=dict)
    wall_s: dict[tuple[str, str, int | None], float] = field(default_factory=dict)

    @property
    def speeds(self) -> list[float]:
        return [float(s) for s in self.follow.currents.speeds_kn]

    def items(self):
        """``(plant, guidance, seed, speed, run)`` for every run, in study order."""
        for (pname, gname, seed), runs in self.runs.items():
            for speed, r in zip(self.speeds, runs, strict=True):
                yield pname, gname, seed, speed, r

    def errors(self):
        """``following_errors``: RMS/max e_y, e_z, time to goal, status per run."""
        import pandas as pd

        return pd.DataFrame([
            {"plant": p, "guidance": g, "seed": seed, "current_kn": speed,
             "current_from_deg": float(self.follow.currents.from_deg),
             "route_problems": len(self.setup.problems),
             "route_notes": "; ".join(self.setup.problems),
             "sim_wall_s": self.wall_s[(p, g, seed)]} | r.summary()
            for p, g, seed, speed, r in self.items()])

    def waypoints(self):
        """``following_waypoints``: each run's closest approach to each waypoint."""
        import pandas as pd

        wp = self.route.waypoints
        return pd.DataFrame([
            {"plant": p, "guidance": g, "seed": seed, "current_kn": speed, "waypoint": i,
             "x": w[0], "y": w[1], "z": w[2], "closest_approach_m": d}
            for p, g, seed, speed, r in self.items()
            for i, (w, d) in enumerate(zip(wp, waypoint_misses(r, wp), strict=True))])

    def model_gap(self):
        """``following_model_gap``: each learned plant against the physics plant."""
        return model_gap(self.runs, self.speeds)

    def metrics(self) -> dict:
        """``{plant_guidance[_s<seed>]: {<speed>kn: summary without the message}}``."""
        return {_key(p, g, seed): {f"{s:.1f}kn": {k: v for k, v in r.summary().items()
                                                   if k != "message"}
                                    for s, r in zip(self.speeds, runs, strict=True)}
                for (p, g, seed), runs in self.runs.items()}

    def save_series(self, folder, every: int) -> None:
        """``<plant>_<guidance>[_s<seed>]_<speed>kn.parquet`` per run: every ``every``-th sample
        and the last."""
        for pname, gname, seed, speed, r in self.items():
            frame = r.frame()
            keep = np.r_[np.arange(0, len(frame), every), len(frame) - 1]
            frame.iloc[np.unique(keep)].to_parquet(
                folder / f"{_key(pname, gname, seed)}_{speed:.1f}kn.parquet", index=False)


def _key(plant: str, guidance: str, seed: int | None) -> str:
    return f"{plant}_{guidance}" + ("" if seed is None else f"_s{seed}")


def sail(route: Route, physics, members: list[tuple], models, follow: FollowSettings,
         setup: Setup, log=print) -> FollowStudy:
    """The physics plant with each of its guidance variants, and every identified ensemble of
    ``members`` (``(plant, method, seed)``, ``control.plants.learned_members``) with each of its
    plant's variants, through every current of ``follow.currents``. The currents of one variant
    are one batch; all the ensembles that sail a variant share one batched plant (its rows:
    ensembles x currents)."""
    from auvid.control.plants import learned_plant

    c = follow.currents
    currents = np.stack([current_vector(float(s), float(c.direction_deg), c.convention)
                         for s in c.speeds_kn])
    study = FollowStudy(route, follow, setup)
    C = len(currents)
    for gname in GUIDANCE:
        los = dataclasses.replace(follow.los, integral=GUIDANCE[gname])
        if "physics" in follow.plants and gname in follow.guidance_of("physics"):
            start = time.perf_counter()
            with _sailing(f"physics plant, {gname} guidance", C, setup) as on_second:
                runs = follow_route(physics, route.waypoints, setup.state0, currents, los,
                                    setup.autopilot, setup.time_limit_s, on_second)
            _record(study, ("physics", gname, None), runs, time.perf_counter() - start, log)
        sailing = [m for m in members if gname in follow.guidance_of(m[0])]
        if not sailing:
            continue
        plant = learned_plant(models, sailing, follow.num_threads, physics.model.n_rps)
        plant.predictor.set_groups(np.repeat(np.arange(len(sailing)), C))
        start = time.perf_counter()
        with _sailing(f"{len(sailing)} learned ensembles, {gname} guidance", len(sailing) * C,
                      setup) as on_second:
            runs = follow_route(plant, route.waypoints, setup.state0,
                                np.tile(currents, (len(sailing), 1)), los, setup.autopilot,
                                setup.time_limit_s, on_second)
        wall = time.perf_counter() - start
        for k, (pname, _method, seed) in enumerate(sailing):
            _record(study, (pname, gname, seed), runs[k * C:(k + 1) * C], wall, log)
    return study


@contextlib.contextmanager
def _sailing(what: str, runs: int, setup: Setup):
    """A progress bar over the simulated seconds of one batch, planned as the route at cruise
    speed and extended (up to the time limit) while runs still sail past it; yields
    ``follow_route``'s ``on_second``."""
    from auvid.progress import Progress

    limit = setup.time_limit_s
    with Progress("follow", f"{what} ({runs} runs), simulated s", setup.nominal_s or limit,
                  unit="sim s") as bar:

        def on_second(t: float, sailing: int) -> None:
            if t >= bar.total and bar.total < limit:
                bar.extend(min(limit, max(t + 1.0, 1.2 * bar.total)))
            bar.set(t, note=f"{sailing} of {runs} sailing")

        yield on_second


def _record(study: FollowStudy, key: tuple, runs: list[FollowRun], wall: float, log) -> None:
    study.runs[key], study.wall_s[key] = runs, wall
    pname, gname, seed = key
    for speed, r in zip(study.speeds, runs, strict=True):
        s = r.summary()
        log(f"[follow] {pname:12s} {gname:4s} {'' if seed is None else f's{seed}':3s} {speed:.1f} kn: "
            f"{r.status:10s} rms e_y {s['rms_e_y_m']:.2f} m, rms e_z {s['rms_e_z_m']:.2f} m "
            f"({r.message})")


MODEL_GAP_COLUMNS = ["plant", "guidance", "seed", "current_kn", "compared_s", "rms_position_diff_m",
                     "max_position_diff_m", "learned_status", "physics_status",
                     "time_to_goal_diff_s", "rms_e_y_diff_m", "rms_e_z_diff_m"]


def model_gap(results: dict[tuple[str, str, int | None], list[FollowRun]], speeds: list[float]):
    """Each learned plant vs the physics plant under the same controller (guidance variant):
    position difference per current.

    The learned run is interpolated onto the physics run's time grid over their common span.
    """
    import pandas as pd

    rows = []
    for pname, gname, seed in results:
        learned, physics = results[(pname, gname, seed)], results.get(("physics", gname, None))
        if not pname.startswith("learned") or physics is None:
            continue
        for speed, a, b in zip(speeds, learned, physics, strict=True):
            t_common = b.t[b.t <= a.t_end]
            pos_a = np.stack([np.interp(t_common, a.t, a.states[:, 6 + j]) for j in range(3)], axis=1)
            diff = np.linalg.norm(pos_a - b.states[: len(t_common), 6:9], axis=1)
            sa, sb = a.summary(), b.summary()
            rows.append({
                "plant": pname, "guidance": gname, "seed": seed, "current_kn": speed,
                "compared_s": float(t_common[-1]) if len(t_common) else 0.0,
                "rms_position_diff_m": float(np.sqrt(np.mean(diff**2))) if len(diff) else float("nan"),
                "max_position_diff_m": float(diff.max()) if len(diff) else float("nan"),
                "learned_status": a.status, "physics_status": b.status,
                "time_to_goal_diff_s": sa["time_to_goal_s"] - sb["time_to_goal_s"],
                "rms_e_y_diff_m": sa["rms_e_y_m"] - sb["rms_e_y_m"],
                "rms_e_z_diff_m": sa["rms_e_z_m"] - sb["rms_e_z_m"],
            })
    return pd.DataFrame(rows, columns=MODEL_GAP_COLUMNS)
