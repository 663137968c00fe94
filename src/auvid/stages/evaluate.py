"""``auvid evaluate``: one-step and free-running accuracy of every trained (method, seed) on the
validation manoeuvres (Table 6), zigzag overshoots (Table 7), turning-circle metrics
(``turning_circle.csv``), figures like Figures 12-19 of the DOFs modelled, and the registry's
champion per DOF chosen by the free-running score."""

from __future__ import annotations

import time
from pathlib import Path

from auvid.config import ConfigError, PathSettings


def run(cfg, *subcommands) -> None:
    from auvid import artifacts, tracking
    from auvid.evaluation.run import evaluate
    from auvid.evaluation.settings import EvaluateSettings
    from auvid.models.settings import RegistrySettings
    from auvid.settings import from_section

    if subcommands:
        raise ConfigError(f"auvid evaluate takes no sub-command, got {list(subcommands)}")
    t0 = time.perf_counter()
    s = from_section(EvaluateSettings, cfg.evaluate, "evaluate")
    registry = from_section(RegistrySettings, cfg.train.registry, "train.registry")
    paths = from_section(PathSettings, cfg.paths, "paths")
    ev = evaluate(Path(paths.models), Path(paths.truth), s)
    ev.metrics["wall_s"] = time.perf_counter() - t0
    tdir, fdir = Path(paths.tables), artifacts.figure_dir(paths, "identification")
    figures = _figures(ev, fdir) if s.figures else []
    with tracking.stage_run(cfg, "evaluate", tags={"reference": ",".join(ev.references)}):
        tracking.log_config(cfg, ["evaluate"])
        for name, frame in ev.tables.items():
            artifacts.write_csv(tdir / name, frame)
            tracking.log_table(frame, name)
        artifacts.write_json(Path(paths.metrics) / "evaluate.json", ev.metrics)
        tracking.log_metrics(ev.metrics)
        tracking.log_files(figures, artifact_path="figures")
        champions = tracking.set_champions(cfg, ev.champions, registry)
    from auvid.progress import say, summary

    if champions:
        say("[evaluate] registry champions (best free-running score): " + ", ".join(
            f"{d}: {ev.champions[d][0]} seed {ev.champions[d][1]} ({v})" for d, v in champions.items()))
    if ev.skipped_references:
        say(f"[evaluate] references {ev.skipped_references} skipped: no truth dataset for these tests")
    if ev.missing_methods:
        say(f"[evaluate] not in the tables (not trained): {ev.missing_methods}")
    summary("evaluate", f"tables -> {tdir}/ ({', '.join(ev.tables)}); {len(figures)} figures -> "
            f"{fdir}/", t0)


def _figures(ev, fdir: Path) -> list[Path]:
    """Figures of the first seed of every method (and the summary panels over seeds)."""
    from auvid.evaluation import figures as fg

    first = {}
    for (method, _seed), per_test in ev.predictions.items():
        first.setdefault(method, per_test)  # seeds in order: the first seed's predictions
    summary = ev.tables["table6_summary.csv"]
    shown = summary[(summary["mode"] != "-") & (summary["reference"] == ev.references[0])]
    out = [fg.state_panels(ev.validation[n], first, n, fdir, ev.dofs) for n in ev.validation]
    out.append(fg.trajectories(ev.validation, first, fdir))
    modes = set(shown["mode"])
    for mode in sorted(modes):
        out.append(fg.r2_radar(shown, mode, ev.dofs, fdir))
        out.append(fg.smape_bars(shown, mode, ev.dofs, fdir))
    if "one-step" in modes:
        out.append(fg.error_violins(ev.validation, first, ev.dofs[0], ev.dofs, fdir))
    if "free-running" in modes and "p" in ev.dofs:
        out.append(fg.roll_rate_errors(ev.validation, first, fdir))
    return out
