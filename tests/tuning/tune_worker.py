"""``python tune_worker.py SLEEP_S [overrides...]``: the tune stage's study loop with a cheap stand-in
objective (a quadratic bowl over the four hyperparameters), run in the current folder."""

from __future__ import annotations

import math
import sys
import time

from auvid.config import compose
from auvid.stages.tune import settings, tune_studies


def bowl(sleep_s: float):
    def objective_for(dof: str):
        def objective(trial):
            lr = trial.suggest_float("lr", 1e-4, 1e-2, log=True)
            wd = trial.suggest_float("weight_decay", 1e-4, 1e-3, log=True)
            n = trial.suggest_int("neurons", 10, 100)
            k = trial.suggest_int("keys", 2, 50)
            time.sleep(sleep_s)
            return (math.log10(lr) + 2.5) ** 2 + (math.log10(wd) + 3.3) ** 2 + ((n - 40) / 90) ** 2 \
                + ((k - 8) / 48) ** 2 + (0.1 if dof == "v" else 0.0)
        return objective
    return objective_for


def main(sleep_s: float, overrides: list[str], worker: bool = False) -> None:
    cfg = compose(overrides)
    tune_studies(cfg, settings(cfg), worker=worker, objective_for=bowl(sleep_s))


if __name__ == "__main__":
    main(float(sys.argv[1]), sys.argv[2:])
