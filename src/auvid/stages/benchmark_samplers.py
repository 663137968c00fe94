"""``auvid benchmark-samplers``: the paper's Figure 9. DBO against the swarm optimisers, CMA-ES
and Optuna's samplers on the benchmark functions, plain and shifted-rotated (config group
``benchmark``) -> reports/tables/sampler_benchmark.csv (per function), sampler_benchmark_ranks.csv
(rank plain vs shifted-rotated per optimiser), reports/metrics/sampler_benchmark.json and the
convergence figures under reports/figures/benchmark/."""

from __future__ import annotations

import time
from pathlib import Path

from auvid.config import ConfigError, PathSettings


def run(cfg, *subcommands: str) -> None:
    from auvid import progress, tracking
    from auvid.artifacts import save_figure, write_csv, write_json
    from auvid.settings import from_section
    from auvid.tuning.comparison import BenchmarkSettings, jobs, rank_table, run_grid, summarise
    from auvid.tuning.figures import convergence_grid

    if subcommands:
        raise ConfigError(f"auvid benchmark-samplers takes no sub-command, got {list(subcommands)}")
    settings = from_section(BenchmarkSettings, cfg.benchmark, "benchmark")
    paths = from_section(PathSettings, cfg.paths, "paths")
    if not settings.enabled:
        switched_off(cfg)
        return
    start = time.perf_counter()
    with tracking.stage_run(cfg, "benchmark-samplers"):
        tracking.log_config(cfg, ["benchmark"])
        with progress.Progress("benchmark-samplers", "optimiser runs", len(jobs(settings)),
                               unit="run") as bar:
            results = run_grid(settings, lambda done, total: bar.set(done))
        table = summarise(results)
        table["note"] = [f"reduced: {settings.reduced[o].describe()}" if o in settings.reduced
                         else "" for o in table["optimiser"]]
        ranks = rank_table(table)
        tables, figures = Path(paths.tables), Path(paths.figures) / "benchmark"
        csvs = [write_csv(tables / "sampler_benchmark.csv", table),
                write_csv(tables / "sampler_benchmark_ranks.csv", ranks)]
        figs = [save_figure(convergence_grid(results, dim, variant),
                            figures / f"benchmark_d{dim}_{variant}.png")
                for dim in settings.dims for variant in settings.variants]
        wall = time.perf_counter() - start
        metrics = {"wall_s": wall, "runs": len(results),
                   "rank": {f"{r.optimiser}_d{r.dim}": {k: r[k] for k in ranks.columns
                                                       if k.startswith("rank_")}
                            for _, r in ranks.iterrows()}}
        metrics_path = write_json(Path(paths.metrics) / "sampler_benchmark.json", metrics)
        tracking.log_table(table, "sampler_benchmark.csv")
        tracking.log_table(ranks, "sampler_benchmark_ranks.csv")
        tracking.log_files(figs, artifact_path="figures")
        tracking.log_metrics({f"{k}.{r.optimiser}_d{r.dim}": float(r[k]) for _, r in ranks.iterrows()
                              for k in ("rank_plain", "rank_shifted-rotated") if k in ranks
                              and r[k] == r[k]})
    progress.say(ranks.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    progress.summary("benchmark-samplers", f"{len(results)} runs; wrote {', '.join(map(str, csvs))}, "
                     f"{metrics_path} and {len(figs)} figures under {figures}", start)


def switched_off(cfg) -> None:
    """``benchmark.enabled: false``: the declared outputs as placeholders that say why."""
    from auvid.artifacts import write_placeholders
    from auvid.config import PathSettings
    from auvid.settings import from_section

    paths = from_section(PathSettings, cfg.paths, "paths")
    why = ("stage benchmark-samplers did not run: switched off in the profile "
           "(benchmark.enabled: false)")
    tables = Path(paths.tables)
    write_placeholders(why, files=[tables / "sampler_benchmark.csv",
                                   tables / "sampler_benchmark_ranks.csv",
                                   Path(paths.metrics) / "sampler_benchmark.json"],
                       dirs=[Path(paths.figures) / "benchmark"])
    from auvid.progress import summary

    summary("benchmark-samplers", f"{why}; wrote placeholders of its outputs")
