"""DBO core against the range of the authors' reference code (Xue & Shen 2023, Table 3 setting):
dimension 30, population 30, 500 iterations, mean of 5 seeds, on F1, F9 and shifted F1.

The reference reaches F1 far below 1e-50 and F9 = 0; the shifted F1 (optimum moved off the
origin) shows the algorithm's pull towards the origin. ``reference_bounds=True`` is the reference's
brood-ball clamping (pinned to X*(1+R) for negative coordinates), for comparison.

    .venv/bin/python benchmarks/dbo_reference.py
"""

from __future__ import annotations

import time

import numpy as np

from auvid.tuning.dbo import DBO
from auvid.tuning.functions import make_objective

SEEDS = range(5)


def main() -> None:
    print("function        clamping    mean of 5 seeds   (min .. max)           s/run")
    for name, shifted in (("F1", False), ("F9", False), ("F1", True)):
        f, lb, ub = make_objective(name, 30, shifted)
        for reference in (False, True):
            start, best = time.perf_counter(), []
            for s in SEEDS:
                best.append(DBO(lb, ub, pop=30, max_iter=500, seed=s,
                                reference_bounds=reference).minimize(f)[1])
            label = f"{'shifted ' if shifted else ''}{name}"
            print(f"{label:<15} {'reference' if reference else 'ordered':<11} {np.mean(best):<17.3e} "
                  f"({min(best):.2e} .. {max(best):.2e})   {(time.perf_counter() - start) / len(SEEDS):.1f}")


if __name__ == "__main__":
    main()
