"""Threshold functions (Eq. 2-4) and the universal threshold."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.denoise.thresholds import (
    get_threshold,
    hard,
    improved,
    mad_sigma,
    soft,
    universal_threshold,
)


@pytest.mark.parametrize("alpha,gamma,lam", [(2.0, 0.5, 1.0), (2.0, 0.5, 0.03), (5.0, 0.2, 3.0),
                                             (0.5, 0.9, 0.1)])
def test_improved_is_continuous_at_plus_minus_lambda(alpha, gamma, lam):
    eps = 1e-9 * lam
    for s in (-1.0, 1.0):
        below = improved(s * (lam - eps), lam, alpha, gamma)
        above = improved(s * (lam + eps), lam, alpha, gamma)
        assert abs(above - below) < 1e-6 * lam
        # both branches meet at lambda * alpha / (1 + alpha)
        assert improved(s * lam, lam, alpha, gamma) == pytest.approx(s * lam * alpha / (1 + alpha))


def test_hard_jumps_at_lambda_but_soft_does_not():
    lam, eps = 1.0, 1e-9
    assert hard(lam + eps, lam) - hard(lam - eps, lam) == pytest.approx(lam)
    assert abs(soft(lam + eps, lam) - soft(lam - eps, lam)) < 1e-6


@pytest.mark.parametrize("name", ["hard", "soft", "improved"])
def test_threshold_functions_are_odd(name):
    thr = get_threshold(name)
    w = np.linspace(-5, 5, 1001)
    lam = np.full_like(w, 1.3)
    np.testing.assert_allclose(thr(-w, lam), -thr(w, lam), atol=1e-15)


def test_improved_tends_to_identity_far_above_lambda_and_to_zero_below():
    lam = 0.2
    w = np.linspace(5 * lam, 50 * lam, 200)
    np.testing.assert_allclose(improved(w, lam), w, atol=1e-6 * lam)
    # soft keeps its bias of lambda there; improved does not
    np.testing.assert_allclose(w - soft(w, lam), lam)
    small = np.linspace(0.0, 0.3 * lam, 50)[1:]
    assert np.all(np.abs(improved(small, lam)) < 1e-3 * lam)
    assert np.all(np.diff(improved(np.linspace(-3, 3, 601), 1.0)) > 0)  # monotone


@pytest.mark.parametrize("name", ["hard", "soft", "improved"])
def test_derivatives_match_finite_differences_away_from_kinks(name):
    thr = get_threshold(name)
    lam = 0.7
    w = np.concatenate([np.linspace(-4, -0.75, 40), np.linspace(-0.65, -0.05, 30),
                        np.linspace(0.05, 0.65, 30), np.linspace(0.75, 4, 40)])
    h = 1e-6
    numeric = (thr(w + h, lam) - thr(w - h, lam)) / (2 * h)
    np.testing.assert_allclose(thr.derivative(w, lam), numeric, rtol=1e-5, atol=1e-7)


def test_zero_threshold_leaves_coefficients_unchanged():
    w = np.array([-2.0, -0.1, 0.0, 0.3])
    np.testing.assert_array_equal(improved(w, 0.0), w)
    np.testing.assert_array_equal(get_threshold("improved").derivative(w, 0.0), np.ones(4))


def test_bad_parameters_and_names_are_errors():
    with pytest.raises(ValueError, match="gamma"):
        get_threshold("improved", gamma=1.5)
    with pytest.raises(ValueError, match="unknown threshold function 'medium'"):
        get_threshold("medium")


def test_mad_sigma_and_universal_threshold_on_gaussian_noise():
    rng = np.random.default_rng(1)
    d = 0.05 * rng.standard_normal(20000)
    assert mad_sigma(d) == pytest.approx(0.05, rel=0.03)
    assert universal_threshold(0.05, 4096) == pytest.approx(0.05 * np.sqrt(2 * np.log(4096)))
    with pytest.raises(ValueError, match="N=1"):
        universal_threshold(0.05, 1)
