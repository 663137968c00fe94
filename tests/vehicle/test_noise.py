"""Sensor noise: seeded, white + Gauss-Markov with the configured statistics."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.vehicle.noise import add_noise, gauss_markov


def test_gauss_markov_has_the_configured_std_and_correlation():
    rng = np.random.default_rng(3)
    dt, tau, sigma = 0.04, 2.0, 0.05
    b = gauss_markov(rng, 400_000, sigma, tau, dt)
    assert np.std(b) == pytest.approx(sigma, rel=0.05)
    lag = int(tau / dt)
    corr = np.corrcoef(b[:-lag], b[lag:])[0, 1]
    assert corr == pytest.approx(np.exp(-1.0), abs=0.03)  # exp(-dt*lag/tau)


def test_add_noise_is_seeded_and_channel_specific():
    cols = {"u": np.ones(5000), "r": np.zeros(5000), "x": np.arange(5000.0)}
    kw = dict(dt=0.04, white_std={"u": 0.02, "r": 0.001}, colored_std={"u": 0.01},
              colored_tau_s=2.0)
    a = add_noise(cols, rng=np.random.default_rng(7), **kw)
    b = add_noise(cols, rng=np.random.default_rng(7), **kw)
    c = add_noise(cols, rng=np.random.default_rng(8), **kw)
    np.testing.assert_array_equal(a["u"], b["u"])
    assert not np.allclose(a["u"], c["u"])
    np.testing.assert_array_equal(a["x"], cols["x"])  # not listed: clean
    assert np.std(a["u"] - 1) > 10 * np.std(a["r"])  # stronger on the linear velocities
    with pytest.raises(ValueError, match="'u'"):
        add_noise(cols, 0.04, {"u": -1.0}, {}, 2.0, np.random.default_rng(0))
