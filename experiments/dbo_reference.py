"""The DBO core at the setting of the DBO paper (Xue & Shen 2023) and Mei et al.'s Figure 9:
dimension 30, population 30, 500 iterations, medians over 20 seeds, on F1-F6 and the multimodal
F9 (Rastrigin), F10 (Ackley), F11 (Griewank), as the authors' benchmark code defines them.

Two cores: the default, which follows the authors' ``DBO.m`` step by step (its ``Bounds`` clamping
of the brood balls; ``tests/tuning/test_dbo_reference.py``), and the ordered-clipping option
(``reference_bounds=False``). Mann-Whitney U (two-sided, scipy) per function; the time per run
is printed as a ratio against the default core measured in the same run.

    python experiments/dbo_reference.py [--seeds 20] [--functions F1,F2,...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import stats

from auvid.tuning.dbo import DBO
from auvid.tuning.functions import make_objective

FUNCTIONS = ("F1", "F2", "F3", "F4", "F5", "F6", "F9", "F10", "F11")
DIM, POP, ITERATIONS = 30, 30, 500


def finals(name: str, seeds: int, reference_bounds: bool) -> tuple[np.ndarray, float]:
    """Final best values over ``seeds`` seeds and the mean wall time per run."""
    f, lb, ub = make_objective(name, DIM)
    start, out = time.perf_counter(), []
    for seed in range(seeds):
        dbo = DBO(lb, ub, pop=POP, max_iter=ITERATIONS, seed=seed, reference_bounds=reference_bounds)
        out.append(dbo.minimize(f)[1])
    return np.array(out), (time.perf_counter() - start) / seeds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--functions", default=",".join(FUNCTIONS))
    args = ap.parse_args()
    print(f"DBO core, dim {DIM}, population {POP}, {ITERATIONS} iterations, median "
          f"[q25, q75] of the final best over seeds 0-{args.seeds - 1}")
    print(f"{'function':<9}{'DBO.m clamping (default)':<34}{'ordered clamping':<34}"
          f"{'Mann-Whitney p':<16}time ordered/default")
    for name in args.functions.split(","):
        ref, t_ref = finals(name, args.seeds, True)
        ordered, t_ord = finals(name, args.seeds, False)
        p = (stats.mannwhitneyu(ref, ordered).pvalue if not np.array_equal(np.sort(ref), np.sort(ordered))
             else 1.0)
        print(f"{name:<9}{_cell(ref):<34}{_cell(ordered):<34}{p:<16.2g}{t_ord / t_ref:.2f} "
              f"({t_ref:.2f} s per default run)")


def _cell(v: np.ndarray) -> str:
    q25, med, q75 = np.quantile(v, [0.25, 0.5, 0.75])
    return f"{med:.3g} [{q25:.2g}, {q75:.2g}]"


if __name__ == "__main__":
    main()
