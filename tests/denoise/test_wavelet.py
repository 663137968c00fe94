"""Denoising over PyWavelets: the shared-decomposition sweep, divergence, capping, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import pywt

from auvid.denoise.synthetic import zigzag_channels
from auvid.denoise.thresholds import get_threshold
from auvid.denoise.wavelet import PAPER_BASES, denoise, level_sweep, max_level, transform_gain


@pytest.fixture(scope="module")
def signals():
    return zigzag_channels(n=1500, seed=3)


@pytest.mark.parametrize("basis", PAPER_BASES)
def test_level_sweep_equals_one_wavedec_per_level(signals, basis):
    noisy, _ = signals
    thr = get_threshold("improved")
    levels = [1, 3, 6, 10]
    for requested, res in zip(levels, level_sweep(noisy, basis, levels, thr, "symmetric"),
                              strict=True):
        assert res.level == min(requested, max_level(noisy.shape[1], basis))
        coeffs = pywt.wavedec(noisy, basis, mode="symmetric", level=res.level, axis=-1)
        lam = np.median(np.abs(coeffs[-1]), axis=-1, keepdims=True) / 0.6745 * np.sqrt(
            2 * np.log(noisy.shape[1]))
        ref = pywt.waverec([coeffs[0]] + [thr(d, lam) for d in coeffs[1:]], basis,
                           mode="symmetric", axis=-1)[:, :noisy.shape[1]]
        np.testing.assert_allclose(res.denoised, ref, atol=1e-12)
        np.testing.assert_allclose(res.lam, lam[:, 0])


def test_denoising_brings_the_signal_closer_to_the_truth(signals):
    noisy, truth = signals
    for name in ("hard", "soft", "improved"):
        x, _ = denoise(noisy, "sym2", 4, name)
        assert np.all(np.mean((x - truth) ** 2, axis=1) < 0.3 * np.mean((noisy - truth) ** 2, axis=1))


@pytest.mark.parametrize("basis,mode", [("db3", "periodization"), ("bior2.4", "symmetric"),
                                        ("sym2", "symmetric")])
def test_divergence_is_the_trace_of_the_jacobian(basis, mode):
    # Hard thresholding is locally linear: nudging one sample by 1e-7 crosses no threshold, so the
    # finite differences give the Jacobian's diagonal exactly; the sweep's divergence must sum to it.
    noisy = zigzag_channels(n=96, seed=4)[0][:2]
    thr = get_threshold("hard")
    res = next(level_sweep(noisy, basis, [2], thr, mode, risk=True))
    h, trace = 1e-7, np.zeros(2)
    for i in range(noisy.shape[1]):
        moved = noisy.copy()
        moved[:, i] += h
        trace += (next(level_sweep(moved, basis, [2], thr, mode)).denoised[:, i]
                  - res.denoised[:, i]) / h
    # exact for every basis and boundary mode: the transform's gain is computed, not sampled
    np.testing.assert_allclose(res.divergence, trace, rtol=1e-5)


def test_transform_gain_is_one_for_an_orthogonal_periodized_transform():
    g_approx, g_detail = transform_gain(256, "db3", "periodization", 3)
    np.testing.assert_allclose(g_approx, 1.0)
    for g in g_detail:
        np.testing.assert_allclose(g, 1.0)


def test_levels_beyond_the_maximum_are_capped(signals):
    noisy, _ = signals
    top = max_level(noisy.shape[1], "dmey")
    assert top < 10
    np.testing.assert_array_equal(denoise(noisy, "dmey", 10)[0], denoise(noisy, "dmey", top)[0])


def test_unknown_basis_is_a_clear_error(signals):
    with pytest.raises(ValueError, match="unknown wavelet basis 'db99'.*dmey"):
        denoise(signals[0], "db99", 3)
    with pytest.raises(ValueError, match="unknown wavelet basis 'morl'"):
        denoise(signals[0], "morl", 3)  # continuous wavelets cannot threshold a DWT


def test_all_nan_channel_is_a_clear_error(signals):
    y = signals[0].copy()
    y[1] = np.nan
    with pytest.raises(ValueError, match="all NaN"):
        denoise(y, "haar", 2)
    y[1] = 0.0
    y[2, 5] = np.inf
    with pytest.raises(ValueError, match="1 NaN/inf values"):
        denoise(y, "haar", 2)


def test_signal_shorter_than_one_level_is_a_clear_error():
    with pytest.raises(ValueError, match="100 samples are shorter than one dmey decomposition level"):
        denoise(np.ones(100), "dmey", 1)


def test_unknown_boundary_mode_is_a_clear_error(signals):
    with pytest.raises(ValueError, match="unknown boundary mode 'mirror'"):
        denoise(signals[0], "haar", 2, mode="mirror")
