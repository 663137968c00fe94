"""Benchmark functions F1-F6 and F9 of the classic 23-function set, plus shifted versions.

Yao, Liu, Lin (1999) "Evolutionary programming made faster", IEEE TEVC 3(2), Table I, as used by the
DBO paper (Xue & Shen 2023, Table 2) and Mei et al. 2024 (Figure 9). All have minimum 0.

A shifted function ``f(x - o)`` moves the optimum from the origin to ``o`` (drawn inside the middle
80 % of the box): an optimiser that is pulled towards the origin, as DBO's Eq. 18 is, can no longer
profit from the optimum sitting there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


def sphere(x):  # F1
    return float(np.sum(x * x))


def schwefel_2_22(x):  # F2
    a = np.abs(x)
    return float(np.sum(a) + np.prod(a))


def schwefel_1_2(x):  # F3
    return float(np.sum(np.cumsum(x) ** 2))


def schwefel_2_21(x):  # F4
    return float(np.max(np.abs(x)))


def rosenbrock(x):  # F5 (minimum at x = 1, f = 0)
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (x[:-1] - 1.0) ** 2))


def step(x):  # F6
    return float(np.sum(np.floor(x + 0.5) ** 2))


def rastrigin(x):  # F9
    return float(np.sum(x * x - 10.0 * np.cos(2 * np.pi * x) + 10.0))


@dataclass(frozen=True)
class Benchmark:
    name: str
    func: Callable[[np.ndarray], float]
    bound: float  # search box [-bound, bound]^d
    optimum: float = 0.0  # where the unshifted minimum lies (every axis)


BENCHMARKS: dict[str, Benchmark] = {
    "F1": Benchmark("F1", sphere, 100.0),
    "F2": Benchmark("F2", schwefel_2_22, 10.0),
    "F3": Benchmark("F3", schwefel_1_2, 100.0),
    "F4": Benchmark("F4", schwefel_2_21, 100.0),
    "F5": Benchmark("F5", rosenbrock, 30.0, optimum=1.0),
    "F6": Benchmark("F6", step, 100.0),
    "F9": Benchmark("F9", rastrigin, 5.12),
}


def shift_vector(name: str, dim: int, seed: int = 12345) -> np.ndarray:
    """Where the shifted version of ``name`` has its minimum: uniform in the middle 80 % of the box."""
    b = BENCHMARKS[name].bound
    rng = np.random.default_rng([seed, dim, int(name[1:])])
    return rng.uniform(-0.8 * b, 0.8 * b, dim)


def make_objective(name: str, dim: int, shifted: bool = False):
    """(objective, lower bounds, upper bounds) for F<n> (``shifted``: minimum moved off the origin)."""
    if name not in BENCHMARKS:
        raise ValueError(f"unknown benchmark function {name!r}; choose from {sorted(BENCHMARKS)}")
    bench = BENCHMARKS[name]
    lb, ub = np.full(dim, -bench.bound), np.full(dim, bench.bound)
    if not shifted:
        return bench.func, lb, ub
    # the function's own minimum (origin, or 1 for Rosenbrock) is moved onto the shift vector
    offset = shift_vector(name, dim) - bench.optimum

    def shifted_func(x):
        return bench.func(np.asarray(x) - offset)

    return shifted_func, lb, ub
