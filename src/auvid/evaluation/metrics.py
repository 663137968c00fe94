"""Error measures of Mei et al. (2024), Sec. 5.3, and the improvement rates of Table 6."""

from __future__ import annotations

import numpy as np


def rmse(y, y_hat) -> float:
    """Root mean square error.  # Eq. 23"""
    y, y_hat = np.asarray(y, float), np.asarray(y_hat, float)
    return float(np.sqrt(np.mean((y_hat - y) ** 2)))


def smape(y, y_hat) -> float:
    """Symmetric mean absolute percentage error in %, 0..200.  # Eq. 22

    Samples where both values are exactly zero count as a perfect prediction (0/0 := 0).
    """
    y, y_hat = np.asarray(y, float), np.asarray(y_hat, float)
    num = np.abs(y_hat - y)
    den = (np.abs(y_hat) + np.abs(y)) / 2.0
    ratio = np.divide(num, den, out=np.zeros_like(num), where=den > 0)
    return float(100.0 * np.mean(ratio))


def r2(y, y_hat) -> float:
    """Coefficient of determination.  # Eq. 24 (nan when y does not vary)."""
    y, y_hat = np.asarray(y, float), np.asarray(y_hat, float)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if ss_tot <= 0:
        return float("nan")
    return float(1.0 - np.sum((y - y_hat) ** 2) / ss_tot)


def scores(y, y_hat) -> dict[str, float]:
    return {"rmse": rmse(y, y_hat), "r2": r2(y, y_hat), "smape": smape(y, y_hat)}


def improvement_rate(metric: str, better: float, worse: float) -> float:
    """Relative improvement of method a (``better``) over b (``worse``) as a fraction.

    For errors (RMSE, SMAPE) (b - a) / b; for R2 (a - b) / |b| (the paper's Table 6 bottom rows).
    """
    if not np.isfinite(better) or not np.isfinite(worse) or worse == 0:
        return float("nan")
    if metric == "r2":
        return float((better - worse) / abs(worse))
    return float((worse - better) / worse)
