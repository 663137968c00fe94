"""Wavelet threshold denoising of manoeuvring-test data (Mei et al. 2024, Section 2).

Pure numpy/PyWavelets: threshold functions (Eq. 2-4), the universal threshold, the basis x level
sweep with the scores of Table 1 and the truth-free selection rule. The stage that reads and writes
datasets is :mod:`auvid.stages.denoise`.
"""

from auvid.denoise.sweep import SweepSettings, best_by_truth, pool, select, sweep
from auvid.denoise.thresholds import (
    THRESHOLD_NAMES,
    get_threshold,
    hard,
    improved,
    mad_sigma,
    soft,
    universal_threshold,
)
from auvid.denoise.wavelet import PAPER_BASES, denoise, max_level

__all__ = [
    "PAPER_BASES", "THRESHOLD_NAMES", "SweepSettings", "best_by_truth", "denoise", "get_threshold",
    "hard", "improved", "mad_sigma", "max_level", "pool", "select", "soft", "sweep",
    "universal_threshold",
]
