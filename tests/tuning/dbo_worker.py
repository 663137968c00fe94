"""A worker process for the multi-process DBO tests: ``python dbo_worker.py URL STUDY N_TRIALS ID``.

Joins the study on the shared storage and runs trials until the study's budget is reached.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import optuna

from auvid.tuning.hpo import open_storage, optimize_to_budget
from auvid.tuning.sampler import DBOSampler


def main(url: str, name: str, n_trials: int, worker: str, sleep_s: float = 0.02) -> None:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = open_storage(url, heartbeat_s=None)
    study = optuna.create_study(study_name=name, storage=storage, load_if_exists=True,
                                sampler=DBOSampler(population_size=4, n_generations=20, seed=7,
                                                   search_space=SPACE))

    def objective(trial):
        x = np.array([trial.suggest_float(f"x{i}", -5, 5) for i in range(3)])
        trial.set_user_attr("worker", worker)
        time.sleep(sleep_s)
        return float(np.sum((x - 1.0) ** 2))

    optimize_to_budget(study, objective, n_trials)


SPACE = {f"x{i}": optuna.distributions.FloatDistribution(-5, 5) for i in range(3)}

if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4],
         float(sys.argv[5]) if len(sys.argv) > 5 else 0.02)
