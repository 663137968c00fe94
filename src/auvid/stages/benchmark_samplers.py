"""``auvid benchmark-samplers``: DBO against Optuna's samplers and the paper's swarm optimisers on
F1-F6 and F9, plain and shifted (Figure 9) -> reports/tables/sampler_benchmark.csv, figures."""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from auvid.config import ConfigError


def _settings(cfg) -> dict:
    from omegaconf import OmegaConf

    from auvid.tuning.comparison import ALL_OPTIMISERS
    from auvid.tuning.functions import BENCHMARKS

    b = OmegaConf.to_container(cfg.tune.benchmark, resolve=True)
    for name in b["optimisers"]:
        if name not in ALL_OPTIMISERS:
            raise ConfigError(f"tune.benchmark.optimisers: unknown optimiser {name!r}; "
                              f"choose from {list(ALL_OPTIMISERS)}")
    for fn in b["functions"]:
        if fn not in BENCHMARKS:
            raise ConfigError(f"tune.benchmark.functions: unknown function {fn!r}; choose from {sorted(BENCHMARKS)}")
    if int(b["budget"]) < 8 or int(b["seeds"]) < 1:
        raise ConfigError(f"tune.benchmark.budget must be >= 8 and seeds >= 1, got {b['budget']}, {b['seeds']}")
    return b


def jobs(b: dict) -> list[tuple]:
    """(optimiser, function, dim, shifted, seed, budget, population) for every run, reductions applied."""
    out = []
    for opt in b["optimisers"]:
        red = (b.get("reduced") or {}).get(opt) or {}
        for dim in red.get("dims", b["dims"]):
            for fn in red.get("functions", b["functions"]):
                for shifted in b["shifted"]:
                    for seed in range(int(b["seeds"])):
                        out.append((opt, fn, int(dim), bool(shifted), int(b["seed0"]) + seed,
                                    int(red.get("budget", b["budget"])), int(b["population"])))
    return out


def _worker_init(optimisers: tuple[str, ...]) -> None:
    # imports that cost seconds once (cmaes, scipy) must not be charged to the first run's timing
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    from auvid.tuning.comparison import run_one

    for opt in {"cmaes", "tpe", "gp", "pso", "random"} & set(optimisers):
        run_one(opt, "F1", 2, False, 0, 8, 4)


def _run(job):
    from auvid.tuning.comparison import run_one

    return run_one(*job)


def run(cfg, *subcommands: str) -> None:
    import pandas as pd

    from auvid import tracking
    from auvid.artifacts import save_figure, write_csv, write_json
    from auvid.tuning.comparison import summarise
    from auvid.tuning.figures import convergence_grid

    if subcommands:
        raise ConfigError(f"auvid benchmark-samplers takes no sub-command, got {list(subcommands)}")
    b = _settings(cfg)
    todo = jobs(b)
    n_jobs = max(1, min(int(b["n_jobs"]), os.cpu_count() or 1))
    print(f"[benchmark-samplers] {len(todo)} runs ({len(b['optimisers'])} optimisers) on {n_jobs} process(es)")
    start = time.perf_counter()
    with tracking.stage_run(cfg, "benchmark-samplers"):
        tracking.log_config(cfg, ["tune.benchmark"])
        results = []
        opts = tuple(b["optimisers"])
        if n_jobs > 1:
            pool = ProcessPoolExecutor(n_jobs, initializer=_worker_init, initargs=(opts,))
            stream = pool.map(_run, todo, chunksize=8)
        else:
            pool = None
            _worker_init(opts)
            stream = map(_run, todo)
        try:
            for k, res in enumerate(stream, 1):
                results.append(res)
                if k % max(1, len(todo) // 10) == 0 and os.environ.get("CI") is None:
                    print(f"  {k}/{len(todo)} runs, {time.perf_counter() - start:.0f} s", flush=True)
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        table = summarise(results)
        reduced = b.get("reduced") or {}
        table["note"] = [
            f"reduced: {reduced[o]}" if o in reduced else "" for o in table["optimiser"]]
        tables, figures = Path(cfg.paths.tables), Path(cfg.paths.figures) / "benchmark"
        csv = write_csv(tables / "sampler_benchmark.csv", table)
        figs = []
        for dim in sorted({r.dim for r in results}):
            for shifted in sorted({r.shifted for r in results}):
                fig = convergence_grid(results, dim, shifted)
                figs.append(save_figure(fig, figures / f"benchmark_d{dim}{'_shifted' if shifted else ''}.png"))
        overall = (table[table["mean_rank"].notna()].groupby("optimiser")["mean_rank"].mean()
                   .sort_values())
        metrics = {"mean_rank": overall.to_dict(),
                   "dbo_median_final": {f"{r.function}_d{r.dim}{'_shifted' if r.shifted else ''}":
                                        r.median_final for r in table.itertuples() if r.optimiser == "dbo"},
                   "wall_s": time.perf_counter() - start}
        metrics_path = write_json(Path(cfg.paths.metrics) / "sampler_benchmark.json", metrics)
        tracking.log_table(table, "sampler_benchmark.csv")
        tracking.log_files(figs, artifact_path="figures")
        import mlflow

        mlflow.log_metrics({f"mean_rank.{k}": float(v) for k, v in overall.items()})
    pd.set_option("display.width", 160)
    print(overall.rename("mean rank (lower is better)").to_string())
    print(f"[benchmark-samplers] wrote {csv}, {metrics_path} and {len(figs)} figures under {figures} "
          f"in {time.perf_counter() - start:.0f} s")
