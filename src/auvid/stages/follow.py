"""``auvid follow``: sail the planned route with 3D LOS + PID through currents (paper Sec. 6.2).

Reads the route (``paths.route/waypoints.csv``), builds the physics plant (always: it measures the
fin signs and the turning radius, and is the comparison plant) and the identified ensembles from
``paths.models`` (:mod:`auvid.control.plants`), sails every (plant, guidance variant) over the
current speeds (:mod:`auvid.control.study`), and writes:

* ``paths.following/<plant>_<guidance>_<speed>kn.parquet`` - time series (states, rudders, e_y, e_z);
* ``paths.tables/following_errors.csv`` - RMS/max e_y, e_z, time to goal, reached, status per run;
* ``paths.tables/following_model_gap.csv`` - learned vs physics position difference per current;
* ``paths.tables/following_waypoints.csv`` - closest approach to each waypoint per run;
* ``paths.metrics/following.json``; figures like Figures 24-26 under ``paths.figures/following/``;
* MLflow: a stage run with one nested run per current speed.
"""

from __future__ import annotations

from pathlib import Path

from auvid import tracking
from auvid.artifacts import atomic_dir, write_csv, write_json, write_placeholders
from auvid.config import ConfigError, PathSettings
from auvid.control import figures
from auvid.control.plants import learned_members, physics_plant
from auvid.control.route import read_route
from auvid.control.settings import FollowSettings
from auvid.control.study import check_limits, prepare, sail
from auvid.progress import say, summary
from auvid.settings import from_section
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings


def run(cfg, *subcommands: str) -> None:
    if subcommands:
        raise ConfigError(f"auvid follow takes no sub-command, got {list(subcommands)}")
    f = from_section(FollowSettings, cfg.follow, "follow")
    paths = from_section(PathSettings, cfg.paths, "paths")
    if not f.enabled:
        switched_off(paths)
        return
    if not cfg.plan.enabled:
        raise ConfigError("follow sails the planned route, but plan.enabled is false: set "
                          "follow.enabled: false too (or plan.enabled: true)")
    vehicle = VehicleParams.from_section(cfg.vehicle)
    campaign = CampaignSettings.of(from_section(ManeuversSettings, cfg.maneuvers, "maneuvers"),
                                   from_section(SimulateSettings, cfg.simulate, "simulate"))
    route = read_route(paths.route)
    check_limits(route, f)  # depth and slope need no simulation: refuse such a route first
    with tracking.stage_run(cfg, "follow", tags={"route_planner": route.info.get("planner", "?")}):
        tracking.log_config(cfg, ["follow"])
        physics = physics_plant(vehicle, campaign, f)
        setup = prepare(route, f, vehicle, physics, log=say)
        tracking.log_params(setup.params())
        study = sail(route, physics, learned_members(f, paths.models), paths.models, f, setup,
                     log=say)

        tables, fig_dir = Path(paths.tables), Path(paths.figures) / "following"
        errors, gap = study.errors(), study.model_gap()
        with atomic_dir(Path(paths.following)) as staging:
            study.save_series(staging, f.save_every)
        write_csv(tables / "following_errors.csv", errors)
        write_csv(tables / "following_model_gap.csv", gap)
        write_csv(tables / "following_waypoints.csv", study.waypoints())
        write_json(Path(paths.metrics) / "following.json", study.metrics())
        with atomic_dir(fig_dir) as staging:
            figures.save_study_figures(study, staging)
        for i, speed in enumerate(study.speeds):
            with tracking.nested_run(cfg, "follow", f"current_{speed:.1f}kn",
                                     tags={"current_kn": speed}):
                tracking.log_param("current_kn", speed)
                for (pname, gname, seed), runs in study.runs.items():
                    s, key = runs[i].summary(), f"{pname}.{gname}" + ("" if seed is None else f".s{seed}")
                    tracking.log_metrics(s, prefix=f"{key}.")
                    tracking.log_param(f"{key}.status", s["status"])
        tracking.log_table(errors, "following_errors.csv")
        tracking.log_table(gap, "following_model_gap.csv")
        tracking.log_files([fig_dir], artifact_path="figures")
    summary("follow", f"wrote {paths.following}/, {tables}/following_errors.csv, "
            f"{tables}/following_model_gap.csv, {tables}/following_waypoints.csv, "
            f"{paths.metrics}/following.json, {fig_dir}/")


def switched_off(paths: PathSettings) -> None:
    """``follow.enabled: false``: the declared outputs as placeholders that say why."""
    why = "stage follow did not run: switched off in the profile (follow.enabled: false)"
    tables = Path(paths.tables)
    write_placeholders(why, files=[tables / "following_errors.csv",
                                   tables / "following_model_gap.csv",
                                   tables / "following_waypoints.csv",
                                   Path(paths.metrics) / "following.json"],
                       dirs=[Path(paths.following), Path(paths.figures) / "following"])
    summary("follow", f"{why}; wrote placeholders of its outputs")
