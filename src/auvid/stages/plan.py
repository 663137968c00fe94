"""``auvid plan``: build the voxel sea model, plan with 3D A*, Theta* and Lazy Theta*, write
Table 8 (indicators), Table 9 (waypoints), ``data/route/`` for path following, and Figure 21."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from auvid.config import ConfigError


def _section(pc, key):
    from omegaconf import OmegaConf

    value = OmegaConf.select(pc, key, default=None)
    return OmegaConf.to_container(value, resolve=True) if value is not None and OmegaConf.is_config(value) else value


def build_sea_model(pc, seed: int = 0):
    """The sea model the config asks for (``plan.source``)."""
    from auvid.planning.bathymetry import sea_model_from_grid
    from auvid.planning.enc import sea_model_from_enc
    from auvid.planning.sea import Margins, synthetic_trench

    m = _section(pc, "margins") or {}
    try:
        margins = Margins(**m)
    except TypeError as exc:
        raise ConfigError(f"plan.margins: {exc}") from exc
    source = pc.source
    if source == "synthetic":
        s = _section(pc, "synthetic")
        return synthetic_trench(shape=s["shape"], resolution=s["resolution"], seed=int(seed),
                                shelf_depth=s["shelf_depth"], trench_depth=s["trench_depth"],
                                trench_width=s["trench_width"], pinnacles=s["pinnacles"],
                                island=s["island"], margins=margins)
    if source == "enc":
        if not pc.enc_path:
            raise ConfigError("plan.source=enc needs plan.enc_path (an S-57 cell, e.g. US5WA22M.000)")
        e = _section(pc, "enc")
        return sea_model_from_enc(Path(pc.enc_path), e["resolution"], margins, e["bbox"],
                                  e["depth_max"], e["tss"], pc.crs)
    if source == "bathymetry":
        if not pc.bathymetry_path:
            raise ConfigError("plan.source=bathymetry needs plan.bathymetry_path (.nc or .npz)")
        b = _section(pc, "bathymetry")
        return sea_model_from_grid(Path(pc.bathymetry_path), b["resolution"], margins, b["bbox"],
                                   b["depth_max"], pc.crs)
    raise ConfigError(f"plan.source must be synthetic, enc or bathymetry, got {source!r}")


def start_goal(pc, model):
    src = _section(pc, pc.source) or {}
    units = pc.units or src.get("units", "grid")
    start = pc.start if pc.start is not None else src.get("start")
    goal = pc.goal if pc.goal is not None else src.get("goal")
    if start is None or goal is None:
        raise ConfigError(f"plan.start and plan.goal are needed for source {pc.source!r}")
    s = model.point_index(list(start), units, "plan.start")
    g = model.point_index(list(goal), units, "plan.goal")
    for name, idx, given in (("plan.start", s, start), ("plan.goal", g, goal)):
        if model.blocked[tuple(idx)]:
            depth = model.to_world(idx)[0, 2]
            raise ValueError(f"{name} {list(given)} ({units}) -> voxel {idx.tolist()} at {depth:.1f} m "
                             "is inside an obstacle or a safety margin (land, seabed + clearance, "
                             "obstruction, no-go zone or shallower than min_depth)")
    return s, g, units


def warm_up() -> float:
    """Compile (or load from numba's cache) the planners on a tiny grid; returns seconds."""
    from auvid.planning.search import PLANNERS, GridPlanner

    t0 = time.perf_counter()
    gp = GridPlanner(np.zeros((3, 3, 3), bool))
    for name in PLANNERS:
        gp.plan((0, 0, 0), (2, 2, 2), name)
    return time.perf_counter() - t0


def run(cfg, *subcommands: str) -> None:
    import mlflow
    import pandas as pd

    from auvid import tracking
    from auvid.artifacts import atomic_dir, figure_dir, save_figure, write_csv, write_json
    from auvid.planning.metrics import route_indicators, waypoint_table
    from auvid.planning.search import PLANNERS, GridPlanner

    if subcommands:
        raise ConfigError(f"auvid plan takes no sub-command, got {list(subcommands)}")
    pc = cfg.plan
    planners = list(pc.planners)
    bad = [p for p in planners if p not in PLANNERS]
    if bad or not planners:
        raise ConfigError(f"plan.planners {planners}: choose from {sorted(PLANNERS)}")
    if pc.route_planner not in planners:
        raise ConfigError(f"plan.route_planner {pc.route_planner!r} is not in plan.planners {planners}")

    with tracking.stage_run(cfg, "plan", tags={"source": pc.source}):
        tracking.log_config(cfg, ["plan"])
        mlflow.log_param("seed", cfg.seed)
        t0 = time.perf_counter()
        model = build_sea_model(pc, cfg.seed)
        build_s = time.perf_counter() - t0
        start, goal, units = start_goal(pc, model)
        jit_s = warm_up()
        gp = GridPlanner(model.blocked, model.resolution, bool(pc.corner_cutting))
        results = {name: gp.plan(start, goal, name) for name in planners}
        route = results[pc.route_planner]

        table8 = pd.DataFrame([route_indicators(model, r) for r in results.values()])
        table9 = pd.DataFrame(waypoint_table(model, route))
        figures = {}
        if pc.figures:
            from auvid.planning.figures import figure_3d, figure_chart, figure_plan

            if pc.get("figures_3d", True):
                figures["route_3d.png"] = figure_3d(model, results)
            figures["route_plan.png"] = figure_plan(model, results)
            figures["route_chart.png"] = figure_chart(model, route)

        # every result is computed: now write, each output atomically
        tables, fig_dir = Path(cfg.paths.tables), figure_dir(cfg, "planning")
        write_csv(tables / "table8_planning.csv", table8)
        write_csv(tables / "table9_waypoints.csv", table9)
        summary = {
            "planner": route.planner, "source": model.source, "grid": model.georeference(),
            "start": {"given": list(pc.start if pc.start is not None else _section(pc, pc.source)["start"]),
                      "units": units, "index": start.tolist(), "ned_m": model.to_world(start)[0].tolist()},
            "goal": {"given": list(pc.goal if pc.goal is not None else _section(pc, pc.source)["goal"]),
                     "units": units, "index": goal.tolist(), "ned_m": model.to_world(goal)[0].tolist()},
            "crs": model.crs, "length_m": route.length, "waypoints": len(table9),
            "straight_line_m": float(np.linalg.norm(model.to_world(goal) - model.to_world(start))),
            "corner_cutting": bool(pc.corner_cutting), "margins": _section(pc, "margins"),
            "lengths_m": {name: r.length for name, r in results.items()},
        }
        with atomic_dir(Path(cfg.paths.route)) as staging:
            write_csv(staging / "waypoints.csv", table9[["index", "x", "y", "z"]])
            write_json(staging / "route.json", summary)
        metrics = {"sea_model_build_s": build_s, "jit_warmup_s": jit_s,
                   "blocked_fraction": float(model.blocked.mean())}
        for row in table8.to_dict("records"):
            for key in ("total_distance_m", "waypoints", "planning_time_s", "expansions", "los_checks",
                        "min_depth_m", "max_depth_m", "average_depth_m"):
                metrics[f"{row['planner']}.{key}"] = row[key]
        metrics_path = write_json(Path(cfg.paths.metrics) / "planning.json", metrics)
        written = [save_figure(fig, fig_dir / name) for name, fig in figures.items()]

        mlflow.log_metrics({k.replace(".", "_"): float(v) for k, v in metrics.items()})
        tracking.log_table(table8, "table8_planning.csv")
        tracking.log_table(table9, "table9_waypoints.csv")
        tracking.log_files([Path(cfg.paths.route)], artifact_path="route")
        tracking.log_files(written, artifact_path="figures")

    print(f"[plan] {model.source}: grid {model.shape} at {model.resolution} m, "
          f"{100 * model.blocked.mean():.1f}% blocked (built in {build_s:.2f} s, JIT {jit_s:.2f} s)")
    for row in table8.to_dict("records"):
        print(f"[plan] {row['algorithm']:>15}: {row['total_distance_m']:8.1f} m, {row['waypoints']:3d} "
              f"waypoints, depth {row['min_depth_m']:.1f}-{row['max_depth_m']:.1f} m, "
              f"{row['planning_time_s'] * 1e3:8.1f} ms, {row['expansions']} expansions, "
              f"{row['los_checks']} LOS checks")
    print(f"[plan] wrote {tables / 'table8_planning.csv'}, {tables / 'table9_waypoints.csv'}, "
          f"{cfg.paths.route}/ (waypoints.csv, route.json), {metrics_path}, {fig_dir}/")
