"""Optimiser comparison on the benchmark functions (the paper's Figure 9), at equal evaluation budgets.

Every optimiser sees the same objective through a recorder that keeps each evaluated value; the
best-so-far curve is the running minimum over evaluations, so population-based optimisers and
one-trial-at-a-time Optuna samplers compare on the same axis. Each function runs plain and
shifted-rotated (``auvid.tuning.functions``): an optimiser whose rank drops from the one to the
other profited from the optimum sitting at the centre of the box.

Statistics: median and IQR of the final value, ranks per seed (the Friedman test across
optimisers, seeds as blocks) and the Wilcoxon signed-rank test of each optimiser against DBO
(paired by seed), both from scipy.stats; trials-to-target; and the optimiser's own time per
evaluation (the benchmark functions cost microseconds). An optimiser run at a reduced budget is
ranked against the others' best-so-far at that same number of evaluations.

This module imports only numpy at module level, so ``BenchmarkSettings`` is cheap to build.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from auvid.settings import Count, Int, settings
from auvid.tuning.dbo import VARIANTS as DBO_OPTIONS
from auvid.tuning.functions import BENCHMARKS, VARIANTS, make_objective

DBO_VARIANTS = tuple(DBO_OPTIONS)
OPTUNA_SAMPLERS = ("tpe", "cmaes-optuna", "gp", "dbo-sampler")
NIAPY = ("pso", "gwo", "hho", "de")
SWARM = ("woa", "ssa", "rime", "bwo")
# CMA-ES through the cmaes library with Optuna's defaults, and uniform random search (Optuna's
# RandomSampler's algorithm) in numpy: both without Optuna's per-trial overhead (ms at dim 30)
LIBRARY = ("cmaes", "random")
ALL_OPTIMISERS = DBO_VARIANTS + NIAPY + SWARM + LIBRARY + OPTUNA_SAMPLERS
REFERENCE = "dbo"  # what the Wilcoxon tests compare against
FUNCTIONS = tuple(BENCHMARKS)
Optimiser = Literal[ALL_OPTIMISERS]
Budget = Annotated[Int, Field(ge=8)]  # function evaluations
Dims = Annotated[tuple[Annotated[Int, Field(ge=2)], ...], Field(min_length=1)]


@settings
class Reduction:
    """What one optimiser runs instead of the full grid (unset: the full grid's value)."""

    budget: Budget | None = None
    functions: tuple[Literal[FUNCTIONS], ...] | None = None
    dims: Dims | None = None
    variants: tuple[Literal[VARIANTS], ...] | None = None
    seeds: Count | None = None

    def describe(self) -> str:
        """The fields set, e.g. ``budget 150, seeds 3`` (the table's note column)."""
        values = ((f.name, getattr(self, f.name)) for f in dataclasses.fields(self))
        return ", ".join(f"{k} {list(v) if isinstance(v, tuple) else v}"
                         for k, v in values if v is not None)


@settings
class BenchmarkSettings:
    """The ``benchmark`` config group (conf/benchmark/*.yaml): the Figure 9 grid."""

    enabled: bool  # false: the stage writes placeholders and the report says it did not run
    functions: tuple[Literal[FUNCTIONS], ...]
    dims: Dims
    variants: tuple[Literal[VARIANTS], ...]
    seeds: Count
    seed0: Int
    budget: Budget  # function evaluations per run
    population: Annotated[Int, Field(ge=4)]
    optimisers: tuple[Optimiser, ...]
    reduced: dict[Optimiser, Reduction]  # (one for an optimiser not run has no effect)
    n_jobs: Count

    def check(self) -> None:
        for opt, red in self.reduced.items():
            if opt in self.optimisers and red.budget is not None and red.budget > self.budget:
                raise ValueError(f"reduced.{opt}.budget={red.budget} exceeds budget={self.budget}")


def jobs(b: BenchmarkSettings) -> list[tuple]:
    """``run_one`` arguments for every run of the grid, reductions applied."""
    out = []
    for opt in b.optimisers:
        red = b.reduced.get(opt, Reduction())
        for dim in red.dims or b.dims:
            for fn in red.functions or b.functions:
                for variant in red.variants or b.variants:
                    for k in range(red.seeds or b.seeds):
                        out.append((opt, fn, int(dim), variant, b.seed0 + k,
                                    red.budget or b.budget, b.population))
    return out


class BudgetSpent(Exception):
    """Raised inside a library's loop when the evaluation budget is used up."""


class Recorder:
    """Counts evaluations of ``func`` and keeps their values; stops the optimiser at the budget."""

    def __init__(self, func, budget: int):
        self.func, self.budget, self.values = func, budget, []

    def __call__(self, x) -> float:
        if len(self.values) >= self.budget:
            raise BudgetSpent
        y = float(self.func(np.asarray(x, float)))
        self.values.append(y)
        return y


@dataclass
class RunResult:
    optimiser: str
    function: str
    dim: int
    variant: str
    seed: int
    budget: int
    curve: np.ndarray  # best-so-far after each evaluation
    wall_s: float


def schedule(budget: int, population: int) -> tuple[int, int]:
    """(population, generations) of a swarm run: the initial population plus the generations fill
    ``budget`` (the paper's 30 x (500 + 1) = 15,030 evaluations); population capped at budget/4."""
    pop = max(4, min(population, budget // 4))
    return pop, max(1, budget // pop - 1)


def run_one(optimiser: str, function: str, dim: int, variant: str, seed: int, budget: int,
            population: int = 30) -> RunResult:
    """One optimiser run of ``budget`` evaluations on ``function`` in ``variant``."""
    func, lb, ub = make_objective(function, dim, variant)
    rec = Recorder(func, budget)
    pop, max_iter = schedule(budget, population)
    start = time.perf_counter()
    try:
        if optimiser in DBO_VARIANTS:
            from auvid.tuning.dbo import DBO

            opt = DBO(lb, ub, pop=pop, max_iter=max_iter, seed=seed, **DBO_OPTIONS[optimiser])
            while True:
                xs = opt.ask()
                opt.tell(xs, [rec(x) for x in xs])
        elif optimiser in SWARM:
            from auvid.tuning.swarm import SWARMS, AskTell

            opt = AskTell(SWARMS[optimiser], lb, ub, pop, max_iter, seed)
            while True:
                x = opt.ask()
                opt.tell(rec(x))
        elif optimiser in NIAPY:
            _run_niapy(optimiser, rec, lb, ub, pop, seed)
        elif optimiser == "cmaes":
            _run_cmaes(rec, lb, ub, seed)
        elif optimiser == "random":
            rng = np.random.default_rng(seed)
            while True:
                rec(lb + (ub - lb) * rng.random(lb.size))
        elif optimiser in OPTUNA_SAMPLERS:
            _run_optuna(optimiser, rec, lb, ub, pop, max_iter, seed)
        else:
            raise ValueError(f"unknown optimiser {optimiser!r}; choose from {list(ALL_OPTIMISERS)}")
    except BudgetSpent:
        pass
    wall = time.perf_counter() - start
    values = np.array(rec.values, float)
    if values.size < budget:  # an optimiser that stopped early keeps its best for the rest
        values = np.concatenate([values, np.full(budget - values.size, np.inf)])
    return RunResult(optimiser, function, dim, variant, seed, budget,
                     np.minimum.accumulate(values), wall)


def _run_niapy(name, rec, lb, ub, pop, seed):
    from niapy.algorithms.basic import (
        DifferentialEvolution,
        GreyWolfOptimizer,
        HarrisHawksOptimization,
        ParticleSwarmAlgorithm,
    )
    from niapy.problems import Problem
    from niapy.task import Task

    class _Problem(Problem):
        def _evaluate(self, x):
            return rec(x)

    vmax = 0.2 * float(np.max(ub - lb))  # niapy's default |v| <= 1.5 is tiny for +-100 boxes
    algo = {
        "pso": lambda: ParticleSwarmAlgorithm(population_size=pop, min_velocity=-vmax,
                                              max_velocity=vmax, seed=seed),
        "gwo": lambda: GreyWolfOptimizer(population_size=pop, seed=seed),
        "hho": lambda: HarrisHawksOptimization(population_size=pop, seed=seed),
        # DE/rand/1/bin with F = 0.5, CR = 0.9 (Storn & Price 1997, J. Global Optim. 11, 341-359);
        # niapy's default F = 1 barely beats random search on the 30-d sphere (4.1e4 vs 3e-2)
        "de": lambda: DifferentialEvolution(population_size=pop, differential_weight=0.5,
                                            crossover_probability=0.9, seed=seed),
    }[name]()
    task = Task(problem=_Problem(dimension=lb.size, lower=lb, upper=ub), max_evals=rec.budget)
    algo.run(task)


def _run_cmaes(rec, lb, ub, seed):
    """CMA-ES (Hansen 2016, arXiv:1604.00772) through the cmaes library with the defaults of
    Optuna's CmaEsSampler: mean at the centre of the box, sigma0 = smallest range / 6, the
    library's default population, no restarts; so it is Optuna's CMA-ES without its per-trial
    overhead."""
    from cmaes import CMA

    opt = CMA(mean=lb + (ub - lb) / 2, sigma=float(np.min(ub - lb)) / 6,
              bounds=np.column_stack([lb, ub]), seed=seed)
    while True:
        xs = [opt.ask() for _ in range(opt.population_size)]
        opt.tell([(x, rec(x)) for x in xs])


def _run_optuna(name, rec, lb, ub, pop, max_iter, seed):
    import optuna

    from auvid.tuning.sampler import DBOSampler

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = {
        "tpe": lambda: optuna.samplers.TPESampler(seed=seed),
        "cmaes-optuna": lambda: optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False),
        "gp": lambda: optuna.samplers.GPSampler(seed=seed),
        "dbo-sampler": lambda: DBOSampler(population_size=pop, n_generations=max_iter, seed=seed),
    }[name]()
    study = optuna.create_study(sampler=sampler)
    names = [f"x{i}" for i in range(lb.size)]

    def objective(trial):
        return rec([trial.suggest_float(n, lo, hi) for n, lo, hi in zip(names, lb, ub, strict=True)])

    study.optimize(objective, n_trials=rec.budget, catch=())


def run_grid(b: BenchmarkSettings, progress=None) -> list[RunResult]:
    """Every run of the grid, on ``b.n_jobs`` processes (capped at the CPU count), in ``jobs``
    order; ``progress(done, total)`` is called after every run.

    Each process does its linear algebra (CMA-ES's eigendecompositions, the rotations) on one
    BLAS thread: a BLAS thread pool in every process oversubscribes the cores, and the small
    products then wait on each other.
    """
    import os
    from concurrent.futures import ProcessPoolExecutor

    from threadpoolctl import threadpool_limits

    todo = jobs(b)
    n_jobs = max(1, min(b.n_jobs, os.cpu_count() or 1))
    results = []
    limits = threadpool_limits(1)  # this process (sequential runs), restored at the end
    if n_jobs > 1:
        pool = ProcessPoolExecutor(n_jobs, initializer=_warm_up, initargs=(b.optimisers,))
        stream = pool.map(_run_job, todo, chunksize=4)
    else:
        pool = None
        _warm_up(b.optimisers)
        stream = map(_run_job, todo)
    try:
        for k, res in enumerate(stream, 1):
            results.append(res)
            if progress is not None:
                progress(k, len(todo))
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        limits.restore_original_limits()
    return results


def _warm_up(optimisers) -> None:
    """One BLAS thread, and the imports that cost seconds once (optuna, cmaes, scipy, niapy) done
    before the first timed run."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    for opt in {"cmaes", "cmaes-optuna", "tpe", "gp", "pso", "random", "dbo-sampler"} & set(optimisers):
        run_one(opt, "F1", 2, "plain", 0, 8, 4)


def _run_job(job) -> RunResult:
    return run_one(*job)


# -- statistics --------------------------------------------------------------------------------
def summarise(results: list[RunResult], reference: str = REFERENCE):
    """One row per (problem, optimiser): final-value statistics, ranks, tests, trials-to-target.

    ``mean_rank`` is the mean over seeds of the optimiser's rank at its own budget
    (``rank_at``), among every optimiser that ran at least that many evaluations on every seed
    (``rank_among`` of them); 1 is best.
    """
    import pandas as pd
    from scipy import stats

    rows = []
    for fn, dim, variant in sorted({(r.function, r.dim, r.variant) for r in results}):
        runs = [r for r in results if (r.function, r.dim, r.variant) == (fn, dim, variant)]
        curves: dict[str, dict[int, np.ndarray]] = {}
        for r in runs:
            curves.setdefault(r.optimiser, {})[r.seed] = r.curve
        finals = {o: {s: float(c[-1]) for s, c in by.items()} for o, by in curves.items()}
        target = float(np.median([r.curve[-1] for r in runs]))  # median final over everything
        full_budget = max(r.budget for r in runs)
        ranks, among = {}, {}
        for opt in curves:
            at = _budget(runs, opt)
            peers = [o for o in curves if _budget(runs, o) >= at]
            seeds = sorted(set.intersection(*(set(curves[o]) for o in peers)))
            matrix = np.array([[curves[o][s][at - 1] for o in peers] for s in seeds])
            if matrix.size:
                ranks[opt] = float(stats.rankdata(matrix, axis=1).mean(axis=0)[peers.index(opt)])
                among[opt] = len(peers)
        same = [o for o in curves if _budget(runs, o) == full_budget]
        seeds = sorted(set.intersection(*(set(curves[o]) for o in same)))
        matrix = np.array([[finals[o][s] for o in same] for s in seeds])
        friedman_p = (float(stats.friedmanchisquare(*matrix.T).pvalue)
                      if len(same) >= 3 and len(seeds) >= 2 and np.ptp(matrix) > 0 else math.nan)
        for opt, by_seed in finals.items():
            vals = np.array([by_seed[s] for s in sorted(by_seed)])
            hits = [int(np.argmax(c <= target)) + 1 if np.any(c <= target) else None
                    for c in curves[opt].values()]
            reached = [h for h in hits if h is not None]
            rows.append({
                "function": fn, "dim": dim, "variant": variant, "optimiser": opt,
                "budget": _budget(runs, opt), "seeds": len(vals),
                "median_final": float(np.median(vals)),
                "q25_final": float(np.quantile(vals, 0.25)), "q75_final": float(np.quantile(vals, 0.75)),
                "mean_final": float(np.mean(vals)),
                "mean_rank": ranks.get(opt, math.nan), "rank_at": _budget(runs, opt),
                "rank_among": among.get(opt, 0),
                "friedman_p": friedman_p,
                "wilcoxon_p_vs_dbo": _wilcoxon(finals, opt, reference),
                "target": target,
                "trials_to_target_median": float(np.median(reached)) if reached else math.nan,
                "reached_target_share": len(reached) / len(hits),
                "ms_per_eval": 1e3 * float(np.mean([r.wall_s / r.budget for r in runs
                                                     if r.optimiser == opt])),
            })
    return pd.DataFrame(rows)


def rank_table(table, plain: str = "plain", moved: str = "shifted-rotated"):
    """Per (dim, optimiser): mean rank over the functions on ``plain`` and on ``moved``, and the
    change (positive: worse once the optimum is off the centre). Sorted by the ``moved`` rank."""
    import pandas as pd

    wide = table.pivot_table(index=["dim", "optimiser"], columns="variant", values="mean_rank",
                             aggfunc="mean")
    out = pd.DataFrame(index=wide.index)
    out[f"rank_{plain}"] = wide.get(plain)
    out[f"rank_{moved}"] = wide.get(moved)
    out["rank_change"] = out[f"rank_{moved}"] - out[f"rank_{plain}"]
    info = table.groupby(["dim", "optimiser"]).agg(budget=("budget", "max"),
                                                   functions=("function", "nunique"),
                                                   rank_among=("rank_among", "max"))
    out = out.join(info).reset_index()
    return out.sort_values(["dim", f"rank_{moved}", f"rank_{plain}"], na_position="last",
                           ignore_index=True)


def _budget(runs, opt) -> int:
    return max(r.budget for r in runs if r.optimiser == opt)


def _wilcoxon(finals, opt, reference) -> float:
    from scipy import stats

    if opt == reference or reference not in finals:
        return math.nan
    common = sorted(set(finals[opt]) & set(finals[reference]))
    a = np.array([finals[opt][s] for s in common])
    b = np.array([finals[reference][s] for s in common])
    if len(common) < 2 or np.allclose(a, b):
        return 1.0 if len(common) >= 2 else math.nan
    return float(stats.wilcoxon(a, b).pvalue)
