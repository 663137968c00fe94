"""Optimiser comparison on the benchmark functions (the paper's Figure 9), at equal evaluation budgets.

Every optimiser sees the same objective through a recorder that keeps each evaluated value; the
best-so-far curve is the running minimum over evaluations, so population-based optimisers and
one-trial-at-a-time Optuna samplers compare on the same axis. Statistics: median and IQR of the
final value, the Friedman test across optimisers (seeds as blocks) and the Wilcoxon signed-rank
test of each optimiser against DBO (paired by seed), both from scipy.stats; trials-to-target; and
the optimiser's own time per evaluation (the benchmark functions cost microseconds).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from auvid.tuning.functions import make_objective

OPTUNA_SAMPLERS = ("random", "tpe", "cmaes", "gp", "dbo-sampler")
NIAPY = ("pso", "gwo", "hho", "de")
SWARM = ("woa", "ssa", "rime", "bwo")
ALL_OPTIMISERS = ("dbo",) + NIAPY + SWARM + OPTUNA_SAMPLERS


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
    shifted: bool
    seed: int
    budget: int
    curve: np.ndarray  # best-so-far after each evaluation
    wall_s: float


def run_one(optimiser: str, function: str, dim: int, shifted: bool, seed: int, budget: int,
            population: int = 30) -> RunResult:
    """One optimiser run of ``budget`` evaluations on F<function> (optionally shifted)."""
    func, lb, ub = make_objective(function, dim, shifted)
    rec = Recorder(func, budget)
    pop = max(4, min(population, budget // 4))
    max_iter = max(1, budget // pop)
    start = time.perf_counter()
    try:
        if optimiser == "dbo":
            from auvid.tuning.dbo import DBO

            opt = DBO(lb, ub, pop=pop, max_iter=max_iter, seed=seed)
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
    return RunResult(optimiser, function, dim, shifted, seed, budget,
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
        "de": lambda: DifferentialEvolution(population_size=pop, seed=seed),
    }[name]()
    task = Task(problem=_Problem(dimension=lb.size, lower=lb, upper=ub), max_evals=rec.budget)
    algo.run(task)


def _run_optuna(name, rec, lb, ub, pop, max_iter, seed):
    import optuna

    from auvid.tuning.sampler import DBOSampler

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = {
        "random": lambda: optuna.samplers.RandomSampler(seed=seed),
        "tpe": lambda: optuna.samplers.TPESampler(seed=seed),
        "cmaes": lambda: optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False),
        "gp": lambda: optuna.samplers.GPSampler(seed=seed),
        "dbo-sampler": lambda: DBOSampler(population_size=pop, n_generations=max_iter, seed=seed),
    }[name]()
    study = optuna.create_study(sampler=sampler)
    names = [f"x{i}" for i in range(lb.size)]

    def objective(trial):
        return rec([trial.suggest_float(n, lo, hi) for n, lo, hi in zip(names, lb, ub, strict=False)])

    study.optimize(objective, n_trials=rec.budget, catch=())


# -- statistics --------------------------------------------------------------------------------
def summarise(results: list[RunResult], reference: str = "dbo"):
    """One row per (problem, optimiser): final-value statistics, ranks, tests, trials-to-target."""
    import pandas as pd
    from scipy import stats

    rows = []
    problems = sorted({(r.function, r.dim, r.shifted) for r in results})
    for fn, dim, shifted in problems:
        runs = [r for r in results if (r.function, r.dim, r.shifted) == (fn, dim, shifted)]
        finals: dict[str, dict[int, float]] = {}
        for r in runs:
            finals.setdefault(r.optimiser, {})[r.seed] = float(r.curve[-1])
        # target: the median final value over all optimisers and seeds of this problem
        target = float(np.median([r.curve[-1] for r in runs]))
        full = [o for o in finals if len(finals[o]) == max(len(v) for v in finals.values())]
        seeds = sorted(set.intersection(*(set(finals[o]) for o in full)))
        # Friedman and ranks over the optimisers that ran every seed at the full budget
        same_budget = [o for o in full if _budget(runs, o) == max(r.budget for r in runs)]
        matrix = np.array([[finals[o][s] for o in same_budget] for s in seeds])
        ranks = stats.rankdata(matrix, axis=1).mean(axis=0) if matrix.size else []
        rank_of = dict(zip(same_budget, ranks, strict=False))
        friedman_p = (stats.friedmanchisquare(*matrix.T).pvalue
                      if len(same_budget) >= 3 and len(seeds) >= 2 else math.nan)
        for opt, by_seed in finals.items():
            vals = np.array([by_seed[s] for s in sorted(by_seed)])
            curves = [r.curve for r in runs if r.optimiser == opt]
            hits = [int(np.argmax(c <= target)) + 1 if np.any(c <= target) else None for c in curves]
            reached = [h for h in hits if h is not None]
            rows.append({
                "function": fn, "dim": dim, "shifted": shifted, "optimiser": opt,
                "budget": _budget(runs, opt), "seeds": len(vals),
                "median_final": float(np.median(vals)),
                "q25_final": float(np.quantile(vals, 0.25)), "q75_final": float(np.quantile(vals, 0.75)),
                "mean_final": float(np.mean(vals)),
                "mean_rank": float(rank_of.get(opt, math.nan)),
                "friedman_p": friedman_p,
                "wilcoxon_p_vs_dbo": _wilcoxon(finals, opt, reference),
                "target": target,
                "trials_to_target_median": float(np.median(reached)) if reached else math.nan,
                "reached_target_share": len(reached) / len(hits),
                "ms_per_eval": 1e3 * float(np.mean([r.wall_s / r.budget for r in runs
                                                     if r.optimiser == opt])),
            })
    return pd.DataFrame(rows)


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
