"""Optimiser comparison: equal budgets, hand-written swarms, statistics, and the stage's outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from auvid.config import ConfigError, compose
from auvid.tuning.comparison import ALL_OPTIMISERS, run_one, summarise
from auvid.tuning.swarm import SWARMS, AskTell


@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarms_stay_in_bounds_and_improve_on_their_first_generation(name):
    # a box centred on the origin, as the benchmark functions have (WOA, BWO and SSA move by
    # products with positions, which assumes that)
    lb, ub = np.full(4, -5.0), np.full(4, 5.0)
    opt = AskTell(SWARMS[name], lb, ub, pop=10, max_iter=30, seed=0)
    target = np.array([1.0, -2.0, 0.5, 3.0])
    values = []
    for _ in range(300):
        x = opt.ask()
        assert np.all(x >= lb) and np.all(x <= ub)
        values.append(float(np.sum(((x - target) / (ub - lb)) ** 2)))
        opt.tell(values[-1])
    assert min(values) < 0.5 * min(values[:10])


@pytest.mark.parametrize("name", [o if o != "gp" else pytest.param(o, marks=pytest.mark.slow)
                                  for o in ALL_OPTIMISERS])
def test_every_optimiser_gets_exactly_the_budget(name):
    budget = 12 if name == "gp" else 40
    r = run_one(name, "F1", 3, True, seed=1, budget=budget, population=8)
    assert r.curve.shape == (budget,)
    assert np.all(np.diff(r.curve) <= 0) and np.isfinite(r.curve[-1])


def test_summary_ranks_and_tests_against_dbo():
    results = [run_one(o, "F1", 4, False, s, 60, 10) for o in ("dbo", "random", "woa") for s in range(4)]
    table = summarise(results)
    assert len(table) == 3 and set(table.optimiser) == {"dbo", "random", "woa"}
    row = table.set_index("optimiser")
    assert row.loc["dbo", "median_final"] < row.loc["random", "median_final"]
    assert row.mean_rank.sum() == pytest.approx(1 + 2 + 3)  # ranks 1..3 averaged over seeds
    assert np.isnan(row.loc["dbo", "wilcoxon_p_vs_dbo"]) and 0 < row.loc["random", "wilcoxon_p_vs_dbo"] <= 1
    assert 0 <= row.loc["random", "reached_target_share"] <= 1


def test_benchmark_stage_writes_table_metrics_and_figures(study_dir):
    from auvid.stages import benchmark_samplers

    cfg = compose(["tune.benchmark.functions=[F1,F9]", "tune.benchmark.seeds=2",
                   "tune.benchmark.budget=24", "tune.benchmark.optimisers=[dbo,random,woa]",
                   "tune.benchmark.shifted=[false,true]", "tune.benchmark.n_jobs=1",
                   "tune.benchmark.reduced={}"])
    benchmark_samplers.run(cfg)
    table = pd.read_csv("reports/tables/sampler_benchmark.csv")
    assert len(table) == 2 * 2 * 3 and (table.budget == 24).all() and (table.seeds == 2).all()
    metrics = json.loads(Path("reports/metrics/sampler_benchmark.json").read_text())
    assert set(metrics["mean_rank"]) == {"dbo", "random", "woa"}
    assert Path("reports/figures/benchmark/benchmark_d4_shifted.png").stat().st_size > 0
    with pytest.raises(ConfigError, match="unknown optimiser"):
        benchmark_samplers.run(compose(["tune.benchmark.optimisers=[dbo,mealpy]"]))
