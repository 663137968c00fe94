"""Benchmark functions: minimum 0 where the literature puts it; shifted ones moved off the origin."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.tuning.functions import BENCHMARKS, make_objective, shift_vector


@pytest.mark.parametrize("name", sorted(BENCHMARKS))
@pytest.mark.parametrize("dim", [4, 30])
def test_minimum_is_zero_at_the_optimum_and_positive_elsewhere(name, dim):
    bench = BENCHMARKS[name]
    f, lb, ub = make_objective(name, dim)
    assert f(np.full(dim, bench.optimum)) == pytest.approx(0.0, abs=1e-12)
    x = np.random.default_rng(0).uniform(lb, ub)
    assert f(x) > 0
    g, _, _ = make_objective(name, dim, shifted=True)
    o = shift_vector(name, dim)
    assert g(o) == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.abs(o) <= 0.8 * bench.bound) and np.linalg.norm(o) > 0
    assert g(np.full(dim, bench.optimum)) > 0  # the origin is no longer optimal


def test_unknown_function_is_named():
    with pytest.raises(ValueError, match="F99"):
        make_objective("F99", 4)
