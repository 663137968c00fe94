"""Variance shares of configuration and seed (``auvid.tuning.variance``)."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.tuning.variance import icc_shares


def table(n, k, sd_config, sd_seed, sd_noise, rng):
    return (rng.normal(0, sd_config, (n, 1)) + rng.normal(0, sd_seed, (1, k))
            + rng.normal(0, sd_noise, (n, k)))


def test_shares_recover_known_variance_components():
    rng = np.random.default_rng(0)
    s = icc_shares(table(4000, 6, 1.0, 0.0, 1.0, rng))
    assert s.share_config == pytest.approx(0.5, abs=0.02)
    assert s.share_seed == pytest.approx(1 - s.share_config)
    assert s.low < s.share_config < s.high and s.high - s.low < 0.05
    # a seed effect common to every configuration counts as the seed's, and the two-way split
    # puts it in seed_common, not in the interaction
    s = icc_shares(table(4000, 40, 1.0, 1.0, 1.0, rng))
    assert s.share_config == pytest.approx(1 / 3, abs=0.05)
    assert s.seed_common == pytest.approx(1 / 3, abs=0.1)
    assert s.interaction == pytest.approx(1 / 3, abs=0.05)


def test_no_configuration_effect_gives_an_interval_reaching_zero():
    rng = np.random.default_rng(1)
    covered = 0
    for _ in range(200):
        s = icc_shares(table(12, 3, 0.0, 0.0, 1.0, rng))
        covered += s.low == 0.0
        assert 0.0 <= s.low <= s.share_config <= s.high <= 1.0
    assert covered >= 180  # a 95 % interval holds the true 0 about 95 % of the time


def test_a_strong_configuration_effect_excludes_zero():
    s = icc_shares(table(12, 3, 3.0, 0.0, 0.3, np.random.default_rng(2)))
    assert s.low > 0.6 and s.share_config > 0.9 and s.interval.startswith("[0.")


def test_bad_tables_are_named():
    with pytest.raises(ValueError, match="shape"):
        icc_shares(np.ones((1, 3)))
    with pytest.raises(ValueError, match="finite"):
        icc_shares(np.array([[1.0, np.inf], [1.0, 2.0]]))
