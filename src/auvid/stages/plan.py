"""``auvid plan``: build the voxel sea model, plan with 3D A*, Theta* and Lazy Theta*, write
Table 8 (indicators), Table 9 (waypoints), ``data/route/`` for path following, and Figure 21."""

from __future__ import annotations

from pathlib import Path

from auvid.config import ConfigError, PathSettings


def run(cfg, *subcommands: str) -> None:
    from auvid import tracking
    from auvid.artifacts import atomic_dir, figure_dir, save_figure, write_csv, write_json
    from auvid.planning.route import plan_route
    from auvid.planning.settings import PlanSettings
    from auvid.settings import from_section

    if subcommands:
        raise ConfigError(f"auvid plan takes no sub-command, got {list(subcommands)}")
    settings = from_section(PlanSettings, cfg.plan, "plan")
    paths = from_section(PathSettings, cfg.paths, "paths")
    if not settings.enabled:
        switched_off(paths)
        return

    with tracking.stage_run(cfg, "plan", tags={"source": settings.source}):
        tracking.log_config(cfg, ["plan"])
        tracking.log_param("seed", cfg.seed)
        plan = plan_route(settings, int(cfg.seed))

        # every result is computed: now write, each output atomically
        tables, fig_dir, route_dir = Path(paths.tables), figure_dir(paths, "planning"), Path(paths.route)
        write_csv(tables / "table8_planning.csv", plan.table8)
        write_csv(tables / "table9_waypoints.csv", plan.table9)
        with atomic_dir(route_dir) as staging:
            write_csv(staging / "waypoints.csv", plan.table9[["index", "x", "y", "z"]])
            write_json(staging / "route.json", plan.summary)
        metrics_path = write_json(Path(paths.metrics) / "planning.json", plan.metrics)
        written = [save_figure(fig, fig_dir / name) for name, fig in plan.figures.items()]

        tracking.log_metrics({k.replace(".", "_"): v for k, v in plan.metrics.items()})
        tracking.log_table(plan.table8, "table8_planning.csv")
        tracking.log_table(plan.table9, "table9_waypoints.csv")
        tracking.log_files([route_dir], artifact_path="route")
        tracking.log_files(written, artifact_path="figures")

    from auvid.progress import say, summary

    say("\n".join(plan.report_lines()))
    summary("plan", f"wrote {tables / 'table8_planning.csv'}, {tables / 'table9_waypoints.csv'}, "
            f"{route_dir}/ (waypoints.csv, route.json), {metrics_path}, {fig_dir}/")


def switched_off(paths: PathSettings) -> None:
    """``plan.enabled: false``: the declared outputs as placeholders that say why."""
    from auvid.artifacts import write_placeholders

    why = "stage plan did not run: switched off in the profile (plan.enabled: false)"
    tables = Path(paths.tables)
    write_placeholders(why, files=[tables / "table8_planning.csv", tables / "table9_waypoints.csv",
                                   Path(paths.metrics) / "planning.json"],
                       dirs=[Path(paths.route), Path(paths.figures) / "planning"])
    from auvid.progress import summary

    summary("plan", f"{why}; wrote placeholders of its outputs")
