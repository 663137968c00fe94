"""Denoising scores of Table 1 (SNR, MSE, NCC) and truth-free risk estimates (SURE, GCV).

The paper scores a denoised signal ``x_hat`` against the noisy signal ``f`` it came from; with a
clean truth ``x`` (simulated data) the same formulas against ``x`` say how good the denoising is.
Pooled versions work on sums of squares so that several tests add up as one long signal.
"""

from __future__ import annotations

import numpy as np


def snr_db(reference, estimate, axis: int = -1):
    """SNR = 10 log10(sum ref^2 / sum (ref - estimate)^2), in dB (Table 1)."""
    reference, estimate = np.asarray(reference, float), np.asarray(estimate, float)
    return snr_from_sums(np.sum(reference**2, axis=axis),
                         np.sum((reference - estimate) ** 2, axis=axis))


def mse(reference, estimate, axis: int = -1):
    """MSE = mean (ref - estimate)^2 (Table 1)."""
    reference, estimate = np.asarray(reference, float), np.asarray(estimate, float)
    return np.mean((reference - estimate) ** 2, axis=axis)


def ncc(reference, estimate, axis: int = -1):
    """NCC = sum ref * estimate / sqrt(sum ref^2 * sum estimate^2) (Table 1)."""
    reference, estimate = np.asarray(reference, float), np.asarray(estimate, float)
    return ncc_from_sums(np.sum(reference * estimate, axis=axis), np.sum(reference**2, axis=axis),
                         np.sum(estimate**2, axis=axis))


def snr_from_sums(signal_energy, error_energy):
    with np.errstate(divide="ignore", invalid="ignore"):
        return 10.0 * np.log10(np.asarray(signal_energy, float) / np.asarray(error_energy, float))


def ncc_from_sums(cross, ref_energy, est_energy):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(cross, float) / np.sqrt(np.asarray(ref_energy, float) * est_energy)


def sure_mse(residual_energy, n, sigma2, divergence):
    """Stein's unbiased estimate of the mean squared error against the (unseen) truth.

    SURE = (||y - x_hat||^2 - N sigma^2 + 2 sigma^2 div x_hat(y)) / N for y = x + white Gaussian noise
    of variance sigma^2 (Stein 1981; Donoho & Johnstone 1995 for wavelet shrinkage).
    """
    return (np.asarray(residual_energy, float) - n * sigma2 + 2.0 * sigma2 * divergence) / n


def sure_sum(residual_energy, noise_trace, noise_div):
    """Stein's unbiased estimate of the squared error ``||x_hat - x||^2`` for Gaussian noise of
    any covariance ``Sigma``: ``||y - x_hat||^2 - tr(Sigma) + 2 tr(Sigma J)``, ``J`` the
    denoiser's Jacobian (Stein 1981; Eldar 2009 for correlated noise). For white noise
    ``tr(Sigma) = N sigma^2`` and ``tr(Sigma J) = sigma^2 div x_hat``, which is :func:`sure_mse`."""
    return (np.asarray(residual_energy, float) - np.asarray(noise_trace, float)
            + 2.0 * np.asarray(noise_div, float))


def gcv(residual_energy, n, divergence):
    """Generalised cross-validation: (||y - x_hat||^2 / N) / (1 - div / N)^2 (Craven & Wahba 1979;
    Jansen, Malfait & Bultheel 1997 for wavelet thresholds). Needs no noise level."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return (np.asarray(residual_energy, float) / n) / (1.0 - np.asarray(divergence, float) / n) ** 2
