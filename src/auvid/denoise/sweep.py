"""The basis x level sweep of Table 1, its scores and the truth-free selection rule.

Selection rule (what picks basis and level on real logs, where no truth exists): minimum Stein's
unbiased risk estimate (SURE) of the mean squared error against the unseen clean signal, pooled over
all tests of a channel. Why SURE: the truth-based score we want to maximise, SNR against the truth,
is ``10 log10(sum x^2 / sum (x - x_hat)^2)``, and for a fixed channel ``sum x^2`` is fixed, so
maximising it is minimising the squared error against the truth - exactly what SURE estimates
without bias for additive white Gaussian noise. The noise level comes from the data (median
absolute deviation of the finest detail coefficients of an orthonormal wavelet, the same for every
basis so that the estimates are comparable) and the denoiser's divergence from the threshold
function's derivative and the transform's gain (:func:`auvid.denoise.wavelet.transform_gain`),
which also covers the non-orthogonal bases (bior2.4, rbio2.4, the near-orthogonal dmey) and every
boundary mode.

Known limit: SURE assumes white noise. Low-frequency (coloured) sensor noise looks like signal to
it (and to GCV and cross-validation alike), so the rule then keeps more than the truth-optimal
combination would. Measured on the default simulated training set (Gauss-Markov std 0.01, 0.006,
0.006 m/s on u, v, w, tau 2 s, beside the white noise), the pick misses the best combination by
truth by 1.47, 0.86, 1.31 dB, and SURE's error estimate at the pick is 33 %, 23 %, 30 % of the true
one (the rest is the coloured noise it cannot see); on the same truth with the white noise alone
the gap is 0.00, 0.01, 0.05 dB. A level-wise SURE (noise variance from each level's MAD,
Johnstone & Silverman 1997) did not close it (1.40, 1.06, 1.35 dB): at the coarse levels where
the coloured noise lives the MAD measures the manoeuvre as well. "Max SNR against the noisy signal" (the
paper's column) cannot select: it always prefers removing the least. GCV (no noise level needed)
is offered as the alternative rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pywt

from auvid.denoise import scores
from auvid.denoise.thresholds import get_threshold, mad_sigma
from auvid.denoise.wavelet import (
    PAPER_BASES,
    check_basis,
    check_mode,
    check_signal,
    level_sweep,
    max_level,
)

NOISE_WAVELET = "db4"  # orthonormal, 4 vanishing moments: its finest details are noise, not signal
RULES = ("sure", "gcv")
CRITERION = {"sure": "sure_mse", "gcv": "gcv"}  # the column each rule minimises


@dataclass
class SweepSettings:
    bases: list[str] = field(default_factory=lambda: list(PAPER_BASES))
    levels: list[int] = field(default_factory=lambda: list(range(1, 11)))
    threshold: str = "improved"
    alpha: float = 2.0
    gamma: float = 0.5
    mode: str = "symmetric"
    level_dependent: bool = False
    probes: int = 2  # random probes for the transform's gain (divergence for SURE, GCV); 0: none
    seed: int = 0

    def __post_init__(self):
        if not self.bases:
            raise ValueError("denoise.bases is empty: name at least one wavelet basis")
        for b in self.bases:
            check_basis(b)
        levels = [int(v) for v in self.levels]
        if not levels or min(levels) < 1:
            raise ValueError(f"denoise.levels must be integers >= 1, got {list(self.levels)}")
        self.levels = sorted(set(levels))
        check_mode(self.mode)
        get_threshold(self.threshold, self.alpha, self.gamma)
        if self.probes < 0:
            raise ValueError(f"denoise.probes must be >= 0, got {self.probes}")


def noise_variance(y: np.ndarray) -> np.ndarray:
    """Per-row white-noise variance from the finest orthonormal detail coefficients (MAD)."""
    _, d1 = pywt.dwt(y, NOISE_WAVELET, mode="symmetric", axis=-1)
    return mad_sigma(d1) ** 2


def sweep(noisy: dict[str, np.ndarray], channels: list[str], settings: SweepSettings,
          truth: dict[str, np.ndarray] | None = None) -> pd.DataFrame:
    """Per-test sums for every (test, channel, basis, level); see :func:`pool` for the table.

    ``noisy[test]`` (and ``truth[test]``) is an array ``(len(channels), n)``, one row per channel.
    """
    thr = get_threshold(settings.threshold, settings.alpha, settings.gamma)
    rng = np.random.default_rng(settings.seed)
    records = []
    for test, y in noisy.items():
        y = np.asarray(y, dtype=float)
        for basis in settings.bases:
            check_signal(y, basis, f"test {test!r} channels {channels}")
        rows, n = y.shape
        x = None if truth is None or test not in truth else np.asarray(truth[test], dtype=float)
        if x is not None and x.shape != y.shape:
            raise ValueError(f"test {test!r}: truth shape {x.shape} differs from the noisy {y.shape}")
        sigma2 = noise_variance(y)
        e_noisy = np.sum(y * y, axis=-1)
        e_truth = np.sum(x * x, axis=-1) if x is not None else np.full(rows, np.nan)
        for basis in settings.bases:
            cap = max_level(n, basis)
            for requested, res in zip(settings.levels,
                                      level_sweep(y, basis, settings.levels, thr, settings.mode,
                                                  settings.level_dependent, settings.probes, rng),
                                      strict=True):
                xh = res.denoised
                err = None if x is None else x - xh
                for c, channel in enumerate(channels):
                    records.append({
                        "test": test, "channel": channel, "basis": basis, "level": requested,
                        "level_used": res.level, "capped": requested > cap, "max_level": cap,
                        "n": n, "lambda": res.lam[c], "sigma2": sigma2[c],
                        "e_noisy": e_noisy[c], "e_residual": np.sum((y[c] - xh[c]) ** 2),
                        "cross_noisy": np.dot(y[c], xh[c]), "e_denoised": np.dot(xh[c], xh[c]),
                        "e_truth": e_truth[c],
                        "e_error": np.nan if err is None else np.dot(err[c], err[c]),
                        "cross_truth": np.nan if x is None else np.dot(x[c], xh[c]),
                        "divergence": np.nan if res.divergence is None else res.divergence[c],
                    })
    return pd.DataFrame.from_records(records)


def pool(per_test: pd.DataFrame) -> pd.DataFrame:
    """Table 1: scores per (channel, basis, level) with all tests pooled as one long signal."""
    df = per_test.assign(
        sure_sum=scores.sure_mse(per_test.e_residual, per_test.n, per_test.sigma2,
                                 per_test.divergence) * per_test.n,
        e_signal_est=per_test.e_noisy - per_test.n * per_test.sigma2,
    )
    sums = ["n", "e_noisy", "e_residual", "cross_noisy", "e_denoised", "e_truth", "e_error",
            "cross_truth", "divergence", "sure_sum", "e_signal_est"]
    keys = ["channel", "basis", "level"]
    g = df.groupby(keys, sort=False)
    t = g[sums].sum(min_count=1).reset_index()
    t["n_tests"] = g.size().to_numpy()
    t["capped_tests"] = g["capped"].sum().to_numpy().astype(int)
    lo, hi = g["level_used"].min().to_numpy(), g["level_used"].max().to_numpy()
    t["levels_used"] = [str(a) if a == b else f"{a}-{b}" for a, b in zip(lo, hi, strict=True)]
    t["lambda"] = g["lambda"].mean().to_numpy()
    out = t[keys + ["levels_used", "capped_tests", "n_tests", "lambda"]].copy()
    out["snr"] = scores.snr_from_sums(t.e_noisy, t.e_residual)  # the paper's way: vs the noisy signal
    out["mse"] = t.e_residual / t.n
    out["ncc"] = scores.ncc_from_sums(t.cross_noisy, t.e_noisy, t.e_denoised)
    out["snr_truth"] = scores.snr_from_sums(t.e_truth, t.e_error)
    out["mse_truth"] = t.e_error / t.n
    out["ncc_truth"] = scores.ncc_from_sums(t.cross_truth, t.e_truth, t.e_denoised)
    out["sure_mse"] = t.sure_sum / t.n
    out["snr_sure"] = scores.snr_from_sums(t.e_signal_est, t.sure_sum)  # estimated truth SNR
    out["gcv"] = scores.gcv(t.e_residual, t.n, t.divergence)
    return out


def select(table: pd.DataFrame, rule: str = "sure") -> dict[str, pd.Series]:
    """Per channel the row the rule picks (ties: the lower level, then the earlier basis)."""
    if rule not in CRITERION:
        raise ValueError(f"unknown selection rule {rule!r}: choose one of {list(RULES)}")
    col = CRITERION[rule]
    if table[col].isna().all():
        raise ValueError(f"selection rule {rule!r} needs the divergence: set denoise.probes >= 1")
    return _argbest(table, col, smallest=True)


def best_by_truth(table: pd.DataFrame) -> dict[str, pd.Series] | None:
    """Per channel the row with the highest SNR against the truth, or None without truth."""
    if table["snr_truth"].isna().all():
        return None
    return _argbest(table, "snr_truth", smallest=False)


def _argbest(table: pd.DataFrame, col: str, smallest: bool) -> dict[str, pd.Series]:
    order = {b: i for i, b in enumerate(dict.fromkeys(table["basis"]))}
    picks = {}
    for channel, rows in table.groupby("channel", sort=False):
        key = rows[col] if smallest else -rows[col]
        ranked = rows.assign(_k=key.fillna(np.inf), _b=rows["basis"].map(order))
        picks[channel] = ranked.sort_values(["_k", "level", "_b"], kind="stable").iloc[0].drop(
            ["_k", "_b"])
    return picks


def capping_notes(per_test: pd.DataFrame) -> list[str]:
    """One line per basis whose requested levels were capped at PyWavelets' maximum."""
    notes = []
    capped = per_test[per_test.capped]
    for basis, rows in capped.groupby("basis", sort=False):
        tests = rows.test.unique()
        lo, hi = rows.max_level.min(), rows.max_level.max()
        notes.append(f"{basis}: levels >= {rows.level.min()} capped at dwt_max_level "
                     f"{lo if lo == hi else f'{lo}-{hi}'} in {len(tests)} of "
                     f"{per_test.test.nunique()} tests (signal too short for deeper levels)")
    return notes


def per_basis_view(table: pd.DataFrame, rule: str = "sure") -> pd.DataFrame:
    """The compact view of the paper's Table 1: per channel and basis the level the rule picks."""
    parts = []
    for basis, rows in table.groupby("basis", sort=False):
        for channel, row in select(rows, rule).items():
            parts.append(row.to_dict() | {"channel": channel, "basis": basis})
    return pd.DataFrame(parts)
