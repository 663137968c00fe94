"""The halving replay decides as the tune stage's pruner does: rungs that agree always keep the
best configuration, and the budget counts every rung's epochs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

SCRIPT = Path(__file__).parents[2] / "experiments" / "halving_replay.py"


@pytest.fixture(scope="module")
def replay():
    spec = importlib.util.spec_from_file_location("halving_replay", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def scores(agree: bool) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    rows = []
    for c in range(10):
        for seed in (0, 1):
            full = rng.uniform(0.5, 1.5)
            cheap = full if agree else 2.0 - full  # the cheap rungs: the same or the reverse order
            for rung, v in (("e1", cheap), ("e5", cheap), ("e20", full)):
                rows.append({"dof": "u", "config": "untuned" if c == 0 else f"c{c}", "seed": seed,
                             "rung": rung, "objective": v, "validation": full})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("agree", [True, False])
def test_the_pick_and_the_budget_follow_the_rungs(replay, tmp_path, agree):
    path = tmp_path / "scores.csv"
    scores(agree).to_csv(path, index=False)
    table = replay.main(["--scores", str(path), "--orders", "20", "--trials", "16",
                         "--out", str(tmp_path / "out.csv")])
    row = table.iloc[0]
    assert row.reached_e1 == 16 and row.reached_e20 < row.reached_e5 < 16
    assert row.budget == pytest.approx((16 + 5 * row.reached_e5 + 20 * row.reached_e20) / 20)
    if agree:  # rungs in the last rung's order: the best is never stopped
        assert row.pick_is_best == 1.0 and row.val_pick == row.val_last_rung_best
    else:  # reversed: the best is stopped at the first rung unless it comes first
        assert row.pick_is_best < 0.5 and row.val_pick > row.val_last_rung_best
