"""Per-trial cost of DBOSampler against TPE, on InMemoryStorage, at 100 and 1,000 trials.

Prints ms/trial for RandomSampler (the reference: Optuna's own bookkeeping + storage, sampling
costs microseconds), DBOSampler and TPESampler; the sampler overhead is the difference to Random.
Target: DBO at or below 1 ms/trial on top of the reference, and below TPE. Timings on a shared
2-core machine are noisy: each figure is the best of ``REPEATS`` runs.

    .venv/bin/python benchmarks/sampler_overhead.py [--quick]
"""

from __future__ import annotations

import sys
import time

import optuna

from auvid.tuning.sampler import DBOSampler

DIM = 4
REPEATS = 3


def objective(trial: optuna.Trial) -> float:
    return sum((trial.suggest_float(f"x{i}", -5, 5) - 1.0) ** 2 for i in range(DIM))


def ms_per_trial(make_sampler, n_trials: int, repeats: int) -> float:
    best = float("inf")
    for r in range(repeats):
        study = optuna.create_study(sampler=make_sampler(r), storage=optuna.storages.InMemoryStorage())
        start = time.perf_counter()
        study.optimize(objective, n_trials=n_trials)
        best = min(best, (time.perf_counter() - start) / n_trials * 1e3)
    return best


def main(quick: bool = False) -> None:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    samplers = {
        "random": lambda s: optuna.samplers.RandomSampler(seed=s),
        "dbo": lambda s: DBOSampler(population_size=30, n_generations=40, seed=s),
        "dbo(pop 4)": lambda s: DBOSampler(population_size=4, n_generations=250, seed=s),
        "tpe": lambda s: optuna.samplers.TPESampler(seed=s),
    }
    sizes = [100] if quick else [100, 1000]
    for n in sizes:
        repeats = 1 if (quick or n >= 1000) else REPEATS
        t = {name: ms_per_trial(make, n, repeats) for name, make in samplers.items()}
        ref = t["random"]
        print(f"\n{n} trials, dim {DIM}, InMemoryStorage (ms per trial; best of {repeats})")
        for name, v in t.items():
            print(f"  {name:<11} {v:7.3f} ms   overhead vs random {v - ref:+7.3f} ms")
        dbo_over, tpe_over = t["dbo"] - ref, t["tpe"] - ref
        print(f"  DBO overhead {dbo_over:.3f} ms/trial (target <= 1 ms: "
              f"{'met' if dbo_over <= 1.0 else 'NOT met'}); TPE/DBO total time ratio "
              f"{t['tpe'] / t['dbo']:.1f}x; TPE/DBO overhead ratio {tpe_over / max(dbo_over, 1e-6):.1f}x")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
