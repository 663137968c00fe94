"""Eq. 22-24 and the improvement rates."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.evaluation.metrics import improvement_rate, r2, rmse, smape


def test_rmse_r2_smape_by_hand():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    y_hat = np.array([1.0, 2.0, 3.0, 6.0])
    assert rmse(y, y_hat) == pytest.approx(1.0)  # sqrt(4 / 4)
    assert r2(y, y_hat) == pytest.approx(1 - 4 / 5)  # SS_tot = 5
    assert smape(y, y_hat) == pytest.approx(100 / 4 * (2 / 5))


def test_smape_range_and_zero_zero():
    assert smape([1.0, -1.0], [-1.0, 1.0]) == pytest.approx(200.0)
    assert smape([0.0, 0.0], [0.0, 0.0]) == 0.0
    rng = np.random.default_rng(0)
    v = smape(rng.normal(size=100), rng.normal(size=100))
    assert 0.0 <= v <= 200.0


def test_perfect_prediction_and_constant_reference():
    y = np.linspace(0, 1, 11)
    assert rmse(y, y) == 0.0 and r2(y, y) == 1.0 and smape(y, y) == 0.0
    assert np.isnan(r2(np.ones(5), np.ones(5)))


def test_improvement_rate_directions():
    assert improvement_rate("rmse", 0.5, 1.0) == pytest.approx(0.5)
    assert improvement_rate("smape", 2.0, 1.0) == pytest.approx(-1.0)
    assert improvement_rate("r2", 0.99, 0.9) == pytest.approx(0.1)
    assert np.isnan(improvement_rate("rmse", 1.0, 0.0))
