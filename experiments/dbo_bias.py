"""DBO's centre bias through Optuna, at the paper's tuning scale: dimension 4, 400 trials (DBO:
population 4 x (99 generations + the initial population)), seeds 0-4.

The sphere (F1, box [-100, 100]^4) and Rastrigin (F9, [-5.12, 5.12]^4), plain (minimum at the box
centre) and shifted (minimum moved to a seeded random point in the middle 80 % of the box,
``auvid.tuning.functions``). Samplers: the paper's DBO (``DBOSampler()``), its ordered clipping
(``reference_bounds=False``), the debiased option (``centre="centroid"``, alone and with the
ordered clipping), Optuna's TPE, CMA-ES and random search, all otherwise with their defaults and
the same seeds. Prints the median [q25, q75] of the best value after 400 trials and
each sampler's wall time per trial, with its ratio to random search's in the same run.

    python experiments/dbo_bias.py [--seeds 5] [--trials 400]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import optuna
from threadpoolctl import threadpool_limits

from auvid.tuning.functions import make_objective
from auvid.tuning.sampler import DBOSampler

DIM, POP = 4, 4
PROBLEMS = [("F1", "plain"), ("F1", "shifted"), ("F9", "plain"), ("F9", "shifted")]


def samplers(seed: int, trials: int) -> dict[str, optuna.samplers.BaseSampler]:
    gens = trials // POP - 1
    return {
        "DBO (paper)": DBOSampler(population_size=POP, n_generations=gens, seed=seed),
        "DBO ordered": DBOSampler(population_size=POP, n_generations=gens, seed=seed,
                                  reference_bounds=False),
        "DBO centroid": DBOSampler(population_size=POP, n_generations=gens, seed=seed,
                                   centre="centroid"),
        "DBO centroid+ordered": DBOSampler(population_size=POP, n_generations=gens, seed=seed,
                                           centre="centroid", reference_bounds=False),
        "TPE": optuna.samplers.TPESampler(seed=seed),
        "CMA-ES": optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False),
        "random": optuna.samplers.RandomSampler(seed=seed),
    }


def best_after(sampler, name: str, variant: str, trials: int) -> float:
    f, lb, ub = make_objective(name, DIM, variant)
    study = optuna.create_study(sampler=sampler)
    study.optimize(lambda t: f(np.array([t.suggest_float(f"x{i}", lb[i], ub[i]) for i in range(DIM)])),
                   n_trials=trials)
    return study.best_value


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--trials", type=int, default=400)
    args = ap.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    threadpool_limits(1)  # CMA-ES's small eigendecompositions on one BLAS thread (shared machine)
    names = list(samplers(0, args.trials))
    best = {(s, p): [] for s in names for p in PROBLEMS}
    wall = dict.fromkeys(names, 0.0)
    for seed in range(args.seeds):
        for problem in PROBLEMS:
            for label, sampler in samplers(seed, args.trials).items():
                start = time.perf_counter()
                best[label, problem].append(best_after(sampler, *problem, args.trials))
                wall[label] += time.perf_counter() - start
    print(f"Best value after {args.trials} trials, dim {DIM}, median [q25, q75] over seeds "
          f"0-{args.seeds - 1}")
    header = "".join(f"{fn} {v:<{30 - len(fn) - 1}}" for fn, v in PROBLEMS)
    print(f"{'sampler':<22}{header}ms/trial (x random)")
    n_runs = args.seeds * len(PROBLEMS) * args.trials
    for label in names:
        cells = "".join(f"{_cell(best[label, p]):<30}" for p in PROBLEMS)
        ms = 1e3 * wall[label] / n_runs
        print(f"{label:<22}{cells}{ms:.2f} ({wall[label] / wall['random']:.1f})")


def _cell(v) -> str:
    q25, med, q75 = np.quantile(v, [0.25, 0.5, 0.75])
    return f"{med:.3g} [{q25:.2g}, {q75:.2g}]"


if __name__ == "__main__":
    main()
