"""How much of a trained model's score the hyperparameters explain, next to the seed.

Every configuration is trained once per replicate seed (``scores`` of shape (configurations,
seeds)). The share of the configuration is the one-way random-effects intra-class correlation
ICC(1) of Shrout and Fleiss (1979), configurations as the groups and seeds as the replicates: the
fraction of the variance of one model's score that lies between configurations. The rest is the
seed's (initial weights, data order, dropout). A tuning can only win what lies between
configurations; where the share is near zero, the best of a study's trials is the luckiest seed,
whatever the sampler.

The seeds are crossed with the configurations (trial ``i`` of every study of seed ``s`` starts
from the same weights), so the seed's share splits in two (two-way random-effects ANOVA without
replication): a part common to every configuration (a good seed is good for all, which does not
change a ranking within one seed) and the configuration-by-seed interaction, which does.

References
----------
Shrout, P. E., Fleiss, J. L. (1979). Intraclass correlations: uses in assessing rater reliability.
Psychological Bulletin 86(2), 420-428.
McGraw, K. O., Wong, S. P. (1996). Forming inferences about some intraclass correlation
coefficients. Psychological Methods 1(1), 30-46 (Case 1; the F-based interval).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Shares:
    """Variance shares of a (configurations, seeds) score table."""

    share_config: float  # ICC(1), clipped at 0 (a negative estimate: no detectable effect)
    share_seed: float  # 1 - share_config
    low: float  # the ICC's confidence interval (clipped to [0, 1])
    high: float
    seed_common: float  # share of the total that is the seed's main effect (two-way)
    interaction: float  # share of the total that is configuration x seed (two-way)
    configs: int
    seeds: int

    @property
    def interval(self) -> str:
        return f"[{self.low:.2f}, {self.high:.2f}]"


def icc_shares(scores, confidence: float = 0.95) -> Shares:
    """The configuration's and the seed's shares of the variance of ``scores`` (C, S), C >= 2
    configurations by S >= 2 seeds, every cell finite (drop a configuration with a failed run
    first)."""
    from scipy.stats import f as f_dist

    y = np.asarray(scores, float)
    if y.ndim != 2 or y.shape[0] < 2 or y.shape[1] < 2:
        raise ValueError(f"icc_shares needs >= 2 configurations x >= 2 seeds, got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError("icc_shares: every score must be finite (drop failed configurations)")
    n, k = y.shape
    grand, rows, cols = y.mean(), y.mean(axis=1), y.mean(axis=0)
    msb = k * np.sum((rows - grand) ** 2) / (n - 1)  # between configurations
    msw = np.sum((y - rows[:, None]) ** 2) / (n * (k - 1))  # within (every seed effect)
    icc = _icc(msb, msw, k)
    a = 1 - confidence
    if msw > 0:
        f = msb / msw
        f_low = f / f_dist.ppf(1 - a / 2, n - 1, n * (k - 1))
        f_high = f * f_dist.ppf(1 - a / 2, n * (k - 1), n - 1)
        low, high = (f_low - 1) / (f_low + k - 1), (f_high - 1) / (f_high + k - 1)
    else:
        low = high = 1.0 if msb > 0 else 0.0
    # two-way split of the seed's part: main effect (common to all) and interaction
    mss = n * np.sum((cols - grand) ** 2) / (k - 1)
    mse = np.sum((y - rows[:, None] - cols[None, :] + grand) ** 2) / ((n - 1) * (k - 1))
    var_c, var_s = max((msb - mse) / k, 0.0), max((mss - mse) / n, 0.0)
    total = var_c + var_s + mse
    clip = lambda v: float(min(max(v, 0.0), 1.0))  # noqa: E731
    return Shares(share_config=clip(icc), share_seed=1 - clip(icc), low=clip(low), high=clip(high),
                  seed_common=float(var_s / total) if total > 0 else 0.0,
                  interaction=float(mse / total) if total > 0 else 0.0, configs=n, seeds=k)


def _icc(msb: float, msw: float, k: int) -> float:
    """ICC(1) = (MSB - MSW) / (MSB + (k - 1) MSW)  (Shrout and Fleiss 1979, Case 1)."""
    den = msb + (k - 1) * msw
    return float((msb - msw) / den) if den > 0 else 0.0


__all__ = ["Shares", "icc_shares"]
