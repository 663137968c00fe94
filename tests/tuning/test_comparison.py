"""Optimiser comparison: equal budgets, hand-written swarms, statistics, and the stage's outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from auvid.config import ConfigError, compose
from auvid.settings import SettingsError, from_section
from auvid.tuning.comparison import (
    ALL_OPTIMISERS,
    BenchmarkSettings,
    jobs,
    rank_table,
    run_one,
    schedule,
    summarise,
)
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
    r = run_one(name, "F1", 3, "shifted-rotated", seed=1, budget=budget, population=8)
    assert r.curve.shape == (budget,)
    assert np.all(np.diff(r.curve) <= 0) and np.isfinite(r.curve[-1])


@pytest.mark.parametrize("name", ["dbo", "dbo-ordered", "dbo-centroid"])
def test_dbo_variants_run_the_core_with_its_named_options(name):
    from auvid.tuning.comparison import DBO_VARIANTS
    from auvid.tuning.dbo import DBO, VARIANTS
    from auvid.tuning.functions import make_objective

    assert set(DBO_VARIANTS) == set(VARIANTS)
    r = run_one(name, "F1", 3, "shifted-rotated", seed=1, budget=40, population=8)
    func, lb, ub = make_objective("F1", 3, "shifted-rotated")
    pop, max_iter = schedule(40, 8)
    opt, values = DBO(lb, ub, pop=pop, max_iter=max_iter, seed=1, **VARIANTS[name]), []
    while len(values) < 40:
        xs = opt.ask()
        opt.tell(xs, [func(x) for x in xs])
        values += [func(x) for x in xs]
    assert r.curve[-1] == min(values[:40])


def test_swarm_schedule_fills_the_budget_with_the_papers_setting():
    assert schedule(15030, 30) == (30, 500)  # 30 x (500 iterations + the initial population)
    assert schedule(40, 30) == (10, 3)


def test_cmaes_through_the_library_converges_on_the_shifted_rotated_sphere():
    r = run_one("cmaes", "F1", 10, "shifted-rotated", seed=0, budget=3000)
    assert r.curve[-1] < 1e-6 * r.curve[0]


def test_summary_ranks_and_tests_against_dbo():
    results = [run_one(o, "F1", 4, "plain", s, 60, 10) for o in ("dbo", "random", "woa") for s in range(4)]
    table = summarise(results)
    assert len(table) == 3 and set(table.optimiser) == {"dbo", "random", "woa"}
    row = table.set_index("optimiser")
    assert row.loc["dbo", "median_final"] < row.loc["random", "median_final"]
    assert row.mean_rank.sum() == pytest.approx(1 + 2 + 3)  # ranks 1..3 averaged over seeds
    assert np.isnan(row.loc["dbo", "wilcoxon_p_vs_dbo"]) and 0 < row.loc["random", "wilcoxon_p_vs_dbo"] <= 1
    assert 0 <= row.loc["random", "reached_target_share"] <= 1


def test_a_reduced_optimiser_is_ranked_at_its_own_budget():
    results = [run_one(o, "F1", 4, v, s, 60, 10) for o in ("dbo", "random") for s in range(3)
               for v in ("plain", "shifted-rotated")]
    results += [run_one("tpe", "F1", 4, v, s, 20, 10) for s in range(2)
                for v in ("plain", "shifted-rotated")]
    table = summarise(results).set_index(["variant", "optimiser"])
    tpe = table.loc[("plain", "tpe")]
    assert tpe.budget == 20 and tpe.rank_at == 20 and tpe.rank_among == 3 and tpe.seeds == 2
    assert table.loc[("plain", "dbo"), "rank_among"] == 2  # at the full budget: dbo and random
    # tpe's rank is taken against the others' best-so-far after 20 evaluations
    at20 = {o: [r.curve[19] for r in results if r.optimiser == o and r.variant == "plain"
                and r.seed < 2] for o in ("dbo", "random", "tpe")}
    ranks = [1 + sum((at20[o][s] < at20["tpe"][s]) + 0.5 * (at20[o][s] == at20["tpe"][s])
                     for o in ("dbo", "random")) for s in range(2)]  # ties share their ranks
    assert tpe.mean_rank == pytest.approx(np.mean(ranks))
    ranks = rank_table(summarise(results))
    assert list(ranks.columns[:4]) == ["dim", "optimiser", "rank_plain", "rank_shifted-rotated"]
    row = ranks.set_index("optimiser").loc["dbo"]
    assert row.rank_change == pytest.approx(row["rank_shifted-rotated"] - row.rank_plain)


def _settings(**changes):
    data = {"enabled": True, "functions": ["F1"], "dims": [4], "variants": ["plain"], "seeds": 2, "seed0": 0,
            "budget": 40, "population": 8, "optimisers": ["dbo", "tpe"], "reduced": {},
            "n_jobs": 1} | changes
    return from_section(BenchmarkSettings, data, "benchmark")


def test_settings_name_the_bad_key_or_value():
    assert len(jobs(_settings(reduced={"tpe": {"budget": 20, "seeds": 1}}))) == 2 + 1
    for changes, message in [({"optimisers": ["dbo", "mealpy"]},
                              r"benchmark.optimisers\[1\]='mealpy': Input should be 'dbo'"),
                             ({"functions": ["F99"]}, r"benchmark.functions\[0\]='F99'"),
                             ({"variants": ["shifted-mirrored"]}, r"benchmark.variants\[0\]="),
                             ({"reduced": {"tpee": {"budget": 10}}}, "benchmark.reduced: key 'tpee'"),
                             ({"reduced": {"tpe": {"budget": 80}}}, "exceeds budget=40"),
                             ({"reduced": {"tpe": {"trials": 8}}}, "benchmark.reduced.tpe.trials"),
                             ({"budget": 4}, "benchmark.budget=4: Input should be greater than or equal to 8")]:
        with pytest.raises(SettingsError, match=message):
            _settings(**changes)
    with pytest.raises(SettingsError, match="benchmark.n_jobs is missing"):
        from_section(BenchmarkSettings, {k: v for k, v in _settings().__dict__.items()
                                         if k != "n_jobs"}, "benchmark")


@pytest.mark.parametrize("profile", ["default", "paper", "smoke"])
def test_every_profile_builds_its_benchmark_settings(profile):
    settings = from_section(BenchmarkSettings, compose([f"study={profile}"]).benchmark, "benchmark")
    assert "dbo" in settings.optimisers and len(jobs(settings)) > 0
    if profile == "paper":  # the paper's setting: dim 30, population 30, 500 iterations, 30 seeds
        assert settings.dims == (30,) and settings.seeds == 30
        assert schedule(settings.budget, settings.population) == (30, 500)
        assert {"F1", "F2", "F3", "F4", "F5", "F6", "F9", "F10", "F11"} <= set(settings.functions)
        assert set(settings.variants) == {"plain", "shifted-rotated"}


def test_benchmark_stage_writes_tables_metrics_and_figures(study_dir):
    from auvid.stages import benchmark_samplers

    cfg = compose(["benchmark.functions=[F1,F9]", "benchmark.seeds=2", "benchmark.dims=[4]",
                   "benchmark.budget=24", "benchmark.optimisers=[dbo,random,woa]",
                   "benchmark.variants=[plain,shifted-rotated]", "benchmark.n_jobs=1"])
    benchmark_samplers.run(cfg)
    table = pd.read_csv("reports/tables/sampler_benchmark.csv")
    assert len(table) == 2 * 2 * 3 and (table.budget == 24).all() and (table.seeds == 2).all()
    ranks = pd.read_csv("reports/tables/sampler_benchmark_ranks.csv")
    assert set(ranks.optimiser) == {"dbo", "random", "woa"} and (ranks.functions == 2).all()
    metrics = json.loads(Path("reports/metrics/sampler_benchmark.json").read_text())
    assert set(metrics["rank"]) == {"dbo_d4", "random_d4", "woa_d4"} and metrics["runs"] == 24
    assert Path("reports/figures/benchmark/benchmark_d4_shifted-rotated.png").stat().st_size > 0
    with pytest.raises(ConfigError, match=r"benchmark\.optimisers\[1\]='mealpy'"):  # at compose time
        compose(["benchmark.optimisers=[dbo,mealpy]"])
