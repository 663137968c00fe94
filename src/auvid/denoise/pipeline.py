"""The denoising study on arrays: sweep, pick per channel, compare thresholds, apply the pick.

Signals are ``{test: array (len(channels), n)}``; tests may differ in length.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from auvid.denoise.sweep import SweepSettings, best_by_truth, pool, select, sweep
from auvid.denoise.wavelet import check_basis, denoise, max_level

# Columns rudders and time live in: never filtered (the inputs must stay what was commanded).
NEVER_FILTERED = ("t", "delta1", "delta2")


def check_channels(channels, available=None) -> list[str]:
    channels = [str(c) for c in channels]
    if not channels:
        raise ValueError("denoise.channels is empty: name at least one column (e.g. [u, v, w])")
    refused = [c for c in channels if c in NEVER_FILTERED]
    if refused:
        raise ValueError(f"denoise.channels {refused}: time and rudder angles are never filtered "
                         f"(rudders are the commanded inputs); remove them from denoise.channels")
    if len(set(channels)) != len(channels):
        raise ValueError(f"denoise.channels has duplicates: {channels}")
    if available is not None:
        missing = [c for c in channels if c not in available]
        if missing:
            raise ValueError(f"denoise.channels {missing} are not columns of the data "
                             f"(have {sorted(available)})")
    return channels


@dataclass
class Choice:
    """What one channel is denoised with, and how the pick scored in the sweep."""

    channel: str
    basis: str
    level: int
    threshold: str
    rule: str
    row: pd.Series  # the pooled Table 1 row of the pick

    def as_dict(self) -> dict:
        return {"basis": self.basis, "level": int(self.level), "threshold": self.threshold,
                "rule": self.rule}


@dataclass
class Study:
    per_test: pd.DataFrame
    table: pd.DataFrame
    choices: dict[str, Choice]
    best: dict[str, pd.Series] | None  # best combination by truth SNR, per channel
    thresholds: pd.DataFrame  # threshold functions compared at each channel's pick


def run_study(noisy: dict[str, np.ndarray], channels: list[str], settings: SweepSettings,
              truth: dict[str, np.ndarray] | None = None, rule: str = "sure",
              fixed: tuple[str, int] | None = None,
              compare: tuple[str, ...] = ("hard", "soft", "improved")) -> Study:
    """Sweep every basis and level, pick per channel by ``rule`` (or ``fixed`` basis, level)."""
    if not noisy:
        raise ValueError("no tests to denoise")
    per_test = sweep(noisy, channels, settings, truth)
    table = pool(per_test)
    if rule == "fixed":
        if fixed is None:
            raise ValueError("denoise.selection=fixed needs denoise.fixed.basis and .level")
        basis, level = str(fixed[0]), int(fixed[1])
        check_basis(basis)
        row_table = pool(sweep(noisy, channels, replace(settings, bases=[basis], levels=[level]),
                               truth))
        rows = {r.channel: r for _, r in row_table.iterrows()}
    else:
        rows = select(table, rule)
    choices = {ch: Choice(ch, str(r.basis), int(r.level), settings.threshold, rule, r)
               for ch, r in rows.items()}
    return Study(per_test, table, choices, best_by_truth(table),
                 compare_thresholds(noisy, channels, settings, choices, truth, compare))


def compare_thresholds(noisy, channels, settings: SweepSettings, choices: dict[str, Choice],
                       truth=None, names=("hard", "soft", "improved")) -> pd.DataFrame:
    """Pooled scores of each threshold function at each channel's chosen basis and level."""
    parts = []
    for c, channel in enumerate(channels):
        ch = choices[channel]
        one = {test: y[c:c + 1] for test, y in noisy.items()}
        one_truth = None if truth is None else {test: x[c:c + 1] for test, x in truth.items()}
        for name in names:
            s = replace(settings, bases=[ch.basis], levels=[ch.level], threshold=name)
            row = pool(sweep(one, [channel], s, one_truth)).assign(threshold=name)
            parts.append(row)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def apply(signals: dict[str, np.ndarray], channels: list[str], choices: dict[str, Choice],
          settings: SweepSettings) -> tuple[dict[str, np.ndarray], dict[str, dict[str, dict]]]:
    """Denoise every test with the chosen combination per channel.

    Returns the denoised arrays and, per channel and test, the level used and the threshold.
    """
    out, used = {}, {ch: {} for ch in channels}
    for test, y in signals.items():
        rows = np.empty_like(np.asarray(y, dtype=float))
        for c, channel in enumerate(channels):
            ch = choices[channel]
            level = min(ch.level, max_level(y.shape[-1], ch.basis))
            rows[c], lam = denoise(y[c], ch.basis, level, ch.threshold, settings.mode,
                                   settings.level_dependent, settings.alpha, settings.gamma)
            used[channel][test] = {"level": int(level), "lambda": float(lam)}
        out[test] = rows
    return out, used
