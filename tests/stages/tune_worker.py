"""``python tune_worker.py SLEEP_S [overrides...]``: the tune stage's study loop (``auvid tune``
without collect) with a cheap stand-in objective, a quadratic bowl over the four hyperparameters
(each round sleeps SLEEP_S), run in the current folder."""

from __future__ import annotations

import math
import sys
import time

from auvid import tracking
from auvid.config import compose
from auvid.tuning.matrix import open_studies, tune_job, tune_studies


def bowl(params: dict, dof: str) -> float:
    return ((math.log10(params["lr"]) + 2.5) ** 2 + (math.log10(params["weight_decay"]) + 3.3) ** 2
            + ((params["neurons"] - 40) / 90) ** 2 + ((params["keys"] - 8) / 48) ** 2
            + (0.1 if dof == "v" else 0.0))


def objective(sleep_s: float):
    def evaluate(tasks):
        time.sleep(sleep_s)
        return [bowl(t.params, t.handle.dof) for t in tasks]
    return evaluate


def main(sleep_s: float, overrides: list[str], worker: bool = False):
    cfg = compose(overrides)
    job = tune_job(cfg)
    handles = open_studies(job)
    tune_studies(job, handles, log=tracking.TuningLog(cfg), worker=worker,
                 objective=objective(sleep_s))
    return cfg, job, handles


if __name__ == "__main__":
    main(float(sys.argv[1]), sys.argv[2:])
