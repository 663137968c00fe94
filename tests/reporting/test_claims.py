"""The claim rules: each verdict follows from tiny result tables built here, seeds and gaps included."""

from __future__ import annotations

import pandas as pd
import pytest

from auvid.reporting import claims as cl

CELLS = (("hzz_10_10", "r"), ("turn_20", "u"), ("vzz_10_10", "q"))


def _accuracy(rmse: dict[str, float], *, seeds=None, extra_rows=(), r2=0.5,
              once=()) -> pd.DataFrame:
    """Free-running Table 6 rows: one moving cell per (test, DOF) with the given RMSE per method
    (a value, a function of the seed or a list over ``CELLS``); the methods in ``once`` are trained
    once: one row per cell, seed empty, in a table whose other methods have ``seeds``."""
    rows = []
    for seed in seeds or [None]:
        for i, (test, dof) in enumerate(CELLS):
            for method, value in rmse.items():
                if method in once and seed != (seeds or [None])[0]:
                    continue
                v = value(seed) if callable(value) else value[i] if isinstance(value, list) else value
                s = None if method in once else seed
                rows.append({"method": method, "mode": "free-running", "test": test, "dof": dof,
                             "rmse": v, "r2": r2, "moves": True, "reference": "truth",
                             "stop_step": None, **({"seed": s} if seeds else {})})
    rows += list(extra_rows)
    return pd.DataFrame(rows)


def test_dbo_losing_on_purpose_makes_the_table6_claim_fail():
    lose = {"dbo-dtcn": 0.02, "dtcn": 0.01, "svr": 0.03, "rf": 0.04}  # DTCN beats DBO-DTCN
    c = cl.beats_baselines({"table6_accuracy": _accuracy(lose)})
    assert c.verdict == cl.FAILS
    assert "100% above DTCN's" in c.ours and "33% below SVM's" in c.ours
    assert "dtcn" in c.reason  # the best method is named
    win = {"dbo-dtcn": 0.01, "dtcn": 0.02, "svr": 0.03, "rf": 0.04}
    assert cl.beats_baselines({"table6_accuracy": _accuracy(win)}).verdict == cl.HOLDS


def test_table6_reads_the_truth_free_run_not_one_step_nor_the_denoised_reference():
    win = _accuracy({"dbo-dtcn": 0.01, "dtcn": 0.02, "svr": 0.03, "rf": 0.04})
    # one-step and denoised-reference rows where DBO-DTCN loses must not change the verdict
    noise = win.assign(mode="one-step", rmse=win["rmse"][::-1].to_numpy())
    denoised = win.assign(reference="denoised", rmse=win["rmse"][::-1].to_numpy())
    table = pd.concat([win, noise, denoised], ignore_index=True)
    c = cl.beats_baselines({"table6_accuracy": table})
    assert c.verdict == cl.HOLDS and "against truth" in c.ours
    # without truth rows the denoised reference is used, and there DBO-DTCN loses
    c = cl.beats_baselines({"table6_accuracy": pd.concat([noise, denoised])})
    assert c.verdict == cl.FAILS and "against denoised" in c.ours


def test_table6_ignores_dofs_that_do_not_move_and_counts_a_stopped_run_as_lost():
    win = {"dbo-dtcn": 0.01, "dtcn": 0.02, "svr": 0.03, "rf": 0.04}
    still = [{"method": m, "mode": "free-running", "test": "vzz_10_10", "dof": "v", "rmse": rmse,
              "r2": -3.4e4, "moves": False, "reference": "truth", "stop_step": None}
             for m, rmse in {"dbo-dtcn": 9.0, "dtcn": 0.001, "svr": 0.001, "rf": 0.001}.items()]
    c = cl.beats_baselines({"table6_accuracy": _accuracy(win, extra_rows=still)})
    assert c.verdict == cl.HOLDS and "3 test x DOF cells" in c.ours
    stopped = _accuracy(win)
    stopped.loc[stopped["method"] == "dbo-dtcn", "stop_step"] = 120  # every DBO run stopped
    assert cl.beats_baselines({"table6_accuracy": stopped}).verdict == cl.FAILS


def test_seeds_are_aggregated_by_the_median_with_their_range():
    # DBO-DTCN beats DTCN in two of three seeds: the median holds, and the range shows the loss
    dbo = {0: 0.01, 1: 0.01, 2: 0.05}
    table = _accuracy({"dbo-dtcn": lambda s: dbo[s], "dtcn": 0.02, "svr": 0.03, "rf": 0.04},
                      seeds=[0, 1, 2])
    c = cl.beats_baselines({"table6_accuracy": table})
    assert c.verdict == cl.HOLDS
    assert "(median; 150% above DTCN's to 50% below DTCN's over 3 seeds)" in c.ours
    dbo = {0: 0.05, 1: 0.05, 2: 0.01}  # now it loses in the median
    table = _accuracy({"dbo-dtcn": lambda s: dbo[s], "dtcn": 0.02, "svr": 0.03, "rf": 0.04},
                      seeds=[0, 1, 2])
    assert cl.beats_baselines({"table6_accuracy": table}).verdict == cl.FAILS


@pytest.mark.parametrize("check", cl.RULES, ids=lambda f: f.__name__)
def test_every_rule_says_not_comparable_when_its_table_is_missing(check):
    c = check({})
    assert c.verdict == cl.NOT_COMPARABLE
    names = [f"no data: {name}.csv is missing: stage {stage} did not write it"
             for name, stage in cl.TABLES.values()]
    assert c.reason in names and c.ours == "-"
    assert c.paper and c.rule and c.section


def test_a_missing_column_is_named():
    table = _accuracy({"dbo-dtcn": 0.01, "dtcn": 0.02}).drop(columns="rmse")
    c = cl.beats_baselines({"table6_accuracy": table})
    assert c.verdict == cl.NOT_COMPARABLE and "has no column rmse" in c.reason


def test_column_names_are_read_from_one_place(monkeypatch):
    table = _accuracy({"dbo-dtcn": 0.01, "dtcn": 0.02}).rename(columns={"rmse": "rmse_truth"})
    monkeypatch.setitem(cl.COLUMNS, "accuracy", {**cl.COLUMNS["accuracy"], "metric": "rmse_truth"})
    assert cl.beats_baselines({"table6_accuracy": table}).verdict == cl.HOLDS


def _threshold(margins: dict[str, float], against="truth") -> pd.DataFrame:
    return pd.DataFrame([{"where": "pick", "channel": ch, "against": against, "snr_hard": 20.0,
                          "snr_soft": 19.0, "snr_improved": 20.0 + m} for ch, m in margins.items()])


def test_improved_threshold_must_win_in_every_channel():
    assert cl.improved_threshold({"table_denoise_threshold_verdict": _threshold(
        {"u": 0.5, "v": 0.1})}).verdict == cl.HOLDS
    c = cl.improved_threshold({"table_denoise_threshold_verdict": _threshold({"u": 0.5, "v": -0.1})})
    assert c.verdict == cl.FAILS and "1 of 2 channels" in c.reason and "v -0.10 dB" in c.ours
    # without a truth the paper's score (against the noisy record) is used and said
    c = cl.improved_threshold({"table_denoise_threshold_verdict": _threshold({"u": 0.5}, "noisy")})
    assert c.verdict == cl.HOLDS and "against the noisy" in c.ours


def test_best_basis_is_scored_against_the_truth_where_there_is_one():
    rows = pd.DataFrame({"channel": "u", "basis": ["dmey", "sym2"], "level": [4, 9],
                         "snr": [38.0, 36.0], "snr_truth": [42.0, 45.0]})
    c = cl.best_basis({"table1_denoise_by_basis": rows})
    assert c.verdict == cl.FAILS and "best is dmey" in c.reason  # the paper's way would pick dmey
    no_truth = rows.drop(columns="snr_truth")
    assert cl.best_basis({"table1_denoise_by_basis": no_truth}).verdict == cl.HOLDS


def _hpo(best: dict[str, float]) -> pd.DataFrame:
    return pd.DataFrame([{"sampler": "dbo", "dof": d, "seed": 0, "best_value": v,
                          "untuned_value": 1.0} for d, v in best.items()])


def test_tuning_must_beat_the_untuned_model_in_free_running_by_more_than_noise():
    within_noise = _accuracy({"dbo-dtcn": 0.0099, "dtcn": 0.01})  # 1 % lower: within the noise
    c = cl.tuning_improves({"table6_accuracy": within_noise, "sampler_hpo": _hpo({"u": 0.5})})
    assert c.verdict == cl.FAILS and "objective is 50% below the untuned" in c.reason
    c = cl.tuning_improves({"table6_accuracy": _accuracy({"dbo-dtcn": 0.009, "dtcn": 0.01})})
    assert c.verdict == cl.HOLDS and "10% below the untuned" in c.ours
    # a better objective does not make a claim about the simulation: DBO-DTCN loses there
    lose = _accuracy({"dbo-dtcn": 0.02, "dtcn": 0.01})
    assert cl.tuning_improves({"table6_accuracy": lose,
                               "sampler_hpo": _hpo({"u": 0.1})}).verdict == cl.FAILS


def test_dbo_must_have_the_best_mean_rank_among_samplers():
    rows = pd.DataFrame([{"sampler": s, "dof": d, "best_value": v, "untuned_value": 9.0}
                         for d in ("u", "v") for s, v in (("dbo", 1.0), ("tpe", 2.0), ("random", 3.0))])
    assert cl.dbo_best_sampler({"sampler_hpo": rows}).verdict == cl.HOLDS
    rows.loc[rows["sampler"] == "tpe", "best_value"] = 0.5
    c = cl.dbo_best_sampler({"sampler_hpo": rows})
    assert c.verdict == cl.FAILS and "best tpe 1.00" in c.ours and "DBO best in 0 of 2" in c.reason


def test_benchmark_ranks_the_papers_optimisers_on_unshifted_f1_to_f6_only():
    rows = []
    for f in ("F1", "F2", "F9"):
        for opt, v in (("dbo", 1.0), ("ssa", 2.0), ("pso", 3.0), ("cmaes", 0.1)):
            rows.append({"function": f, "shifted": False, "optimiser": opt, "median_final": v})
            rows.append({"function": f, "shifted": True, "optimiser": opt, "median_final": 4 - v})
    rows.append({"function": "F9", "shifted": False, "optimiser": "ssa", "median_final": 0.0})
    c = cl.dbo_best_optimiser({"sampler_benchmark": pd.DataFrame(rows)})
    # CMA-ES (not in the paper), F9 and the shifted variants do not count
    assert c.verdict == cl.HOLDS and "first on 2 of 2" in c.ours
    assert "on the shifted functions DBO ranks 3.0" in c.reason


def test_a_missing_overshoot_counts_as_a_miss():
    rows = pd.DataFrame([
        {"method": "data (denoised)", "test": "vzz_10_10", "first_osa_error_pct": 0.0,
         "second_osa_error_pct": 0.0},
        {"method": "dbo-dtcn", "test": "vzz_10_10", "first_osa_error_pct": 1.0,
         "second_osa_error_pct": None},
        {"method": "dtcn", "test": "vzz_10_10", "first_osa_error_pct": 30.0,
         "second_osa_error_pct": 40.0}])
    c = cl.overshoot_best({"table7_overshoot": rows})
    assert c.verdict == cl.FAILS and "+1 % / none (best dtcn)" in c.ours
    rows.loc[1, "second_osa_error_pct"] = -3.0
    assert cl.overshoot_best({"table7_overshoot": rows}).verdict == cl.HOLDS


def _planning(lazy_distance: float) -> pd.DataFrame:
    return pd.DataFrame({"planner": ["astar", "theta", "lazy_theta"],
                         "total_distance_m": [440.0, 410.0, lazy_distance],
                         "waypoints": [39, 8, 9], "los_checks": [0, 100_000, 10_000],
                         "planning_time_s": [0.03, 0.1, 0.03]})


def test_lazy_theta_must_be_short_with_fewer_checks():
    assert cl.lazy_theta_route({"table8_planning": _planning(411.0)}).verdict == cl.HOLDS
    c = cl.lazy_theta_route({"table8_planning": _planning(420.0)})
    assert c.verdict == cl.FAILS and c.reason == "not within 1% of Theta*"


def _following(reached: dict[float, list[bool]]) -> pd.DataFrame:
    rows = []
    for current, per_seed in reached.items():
        for seed, ok in enumerate(per_seed):
            rows.append({"plant": "learned", "guidance": "los", "current_kn": current,
                         "reached": ok, "rms_e_y_m": 0.5, "rms_e_z_m": 1.0, "seed": seed})
            rows.append({"plant": "physics", "guidance": "los", "current_kn": current,
                         "reached": True, "rms_e_y_m": 0.5, "rms_e_z_m": 0.1, "seed": seed})
    return pd.DataFrame(rows)


def test_following_must_reach_the_goal_at_every_current_in_most_seeds():
    c = cl.follows_through_currents({"following_errors": _following(
        {0.0: [True, True, True], 0.5: [True, False, True]})})
    assert c.verdict == cl.HOLDS and "majority of 3 seeds" in c.ours
    c = cl.follows_through_currents({"following_errors": _following(
        {0.0: [True, True, True], 0.5: [False, False, True]})})
    assert c.verdict == cl.FAILS and "missed at 0.5 kn" in c.ours and "physics 2 of 2" in c.reason


def test_the_committed_tables_give_a_verdict_for_every_claim(repo_root):
    found = cl.check_all(cl.load_tables(repo_root / "reports" / "tables"))
    assert [c.key for c in found] == ["threshold", "basis", "tuning", "samplers", "benchmark",
                                      "accuracy", "overshoot", "planning", "following", "hybrid"]
    paper = [c for c in found if c.key != "hybrid"]
    assert {c.verdict for c in paper} <= {cl.HOLDS, cl.FAILS}  # every table is there
    ours = found[-1]  # the committed study trained no hybrid
    if "hybrid" not in set(cl.load_tables(repo_root / "reports" / "tables")["table6_accuracy"]
                           ["method"]):
        assert ours.verdict == cl.NOT_COMPARABLE and ours.reason == "no hybrid model was trained"
    frame = cl.claims_frame(found)
    assert list(frame.columns) == ["key", "where", "claim", "paper", "ours", "verdict", "reason",
                                   "rule", "section"]


# -- methods trained once ------------------------------------------------------------------------
def test_a_method_trained_once_joins_every_seeds_comparison():
    # SVR trained once (seed empty) beside seeded DTCNs: it is compared in every seed, not dropped
    table = _accuracy({"dbo-dtcn": lambda s: 0.01 + 0.001 * s, "dtcn": 0.02, "svr": 0.03,
                       "rf": 0.04}, seeds=[0, 1, 2], once=("svr",))
    assert table.loc[table["method"] == "svr", "seed"].isna().all()
    c = cl.beats_baselines({"table6_accuracy": table})
    assert c.verdict == cl.HOLDS
    assert "below SVM's (median;" in c.ours and "over 3 seeds" in c.ours
    assert cl.n_seeds(table) == 3
    everyone = cl.every_seed(table)
    assert set(everyone.loc[everyone["method"] == "svr", "seed"]) == {0, 1, 2}


def test_a_table_of_runs_all_trained_once_is_one_run():
    table = _accuracy({"dbo-dtcn": 0.01, "dtcn": 0.02}).assign(seed=None)
    assert cl.n_seeds(table) == 1
    assert cl.per_seed(table, lambda g: len(g)).values == (6.0,)


def test_the_overshoot_verdict_counts_a_model_trained_once():
    rows = pd.DataFrame([
        {"method": "data (denoised)", "seed": None, "test": "zz", "first_osa_error_pct": 0.0,
         "second_osa_error_pct": 0.0},
        *({"method": "dbo-dtcn", "seed": s, "test": "zz", "first_osa_error_pct": 10.0,
           "second_osa_error_pct": 10.0} for s in (0, 1, 2)),
        {"method": "mechanistic", "seed": None, "test": "zz", "first_osa_error_pct": 1.0,
         "second_osa_error_pct": 1.0}])
    c = cl.overshoot_best({"table7_overshoot": rows})
    assert c.verdict == cl.FAILS and "(best mechanistic)" in c.ours


# -- the floor: no model simulates ---------------------------------------------------------------
def test_where_no_model_simulates_the_ranking_is_not_a_verdict():
    win = {"dbo-dtcn": 0.01, "dtcn": 0.02, "svr": 0.03, "rf": 0.04}
    c = cl.beats_baselines({"table6_accuracy": _accuracy(win, r2=-0.4)})
    assert c.verdict == cl.NO_MODEL_SIMULATES
    assert "every free-running R2 of dbo-dtcn, dtcn, svr, rf is below 0" in c.reason
    assert "in all 3 (test, DOF) cells, the highest -0.40" in c.reason
    assert "by the rule alone: holds" in c.reason and "67% below SVM's" in c.ours
    assert "`no model simulates`" in c.rule
    lose = {"dbo-dtcn": 0.02, "dtcn": 0.01}
    c = cl.tuning_improves({"table6_accuracy": _accuracy(lose, r2=-2.0)})
    assert c.verdict == cl.NO_MODEL_SIMULATES and "by the rule alone: does not hold" in c.reason


def test_one_model_that_simulates_one_cell_lifts_the_floor():
    win = {"dbo-dtcn": 0.01, "dtcn": 0.02, "svr": 0.03, "rf": 0.04}
    table = _accuracy(win, r2=-0.4)
    table.loc[(table["method"] == "rf") & (table["test"] == "turn_20"), "r2"] = 0.1
    assert cl.beats_baselines({"table6_accuracy": table}).verdict == cl.HOLDS
    # a model not compared does not lift it; a run stopped early counts as not simulating
    table = _accuracy(win, r2=-0.4, extra_rows=[
        {"method": "mechanistic", "mode": "free-running", "test": "turn_20", "dof": "u",
         "rmse": 0.001, "r2": 0.99, "moves": True, "reference": "truth", "stop_step": None}])
    assert cl.beats_baselines({"table6_accuracy": table}).verdict == cl.NO_MODEL_SIMULATES
    stopped = _accuracy(win, r2=-0.4)
    stopped.loc[stopped["method"] == "rf", ["r2", "stop_step"]] = [0.3, 40]
    assert cl.beats_baselines({"table6_accuracy": stopped}).verdict == cl.NO_MODEL_SIMULATES
    # without an R2 column the floor cannot be told: the rule's verdict stands
    no_r2 = _accuracy(win, r2=-0.4).drop(columns="r2")
    assert cl.beats_baselines({"table6_accuracy": no_r2}).verdict == cl.HOLDS


def test_the_overshoot_floor_reads_the_free_runs_of_the_zigzag_tests():
    osa = pd.DataFrame([
        {"method": "data (denoised)", "test": "hzz_10_10", "first_osa_error_pct": 0.0,
         "second_osa_error_pct": 0.0},
        {"method": "dbo-dtcn", "test": "hzz_10_10", "first_osa_error_pct": 1.0,
         "second_osa_error_pct": -3.0},
        {"method": "dtcn", "test": "hzz_10_10", "first_osa_error_pct": 30.0,
         "second_osa_error_pct": 40.0}])
    acc = _accuracy({"dbo-dtcn": 0.01, "dtcn": 0.02}, r2=-1.0)
    c = cl.overshoot_best({"table7_overshoot": osa, "table6_accuracy": acc})
    assert c.verdict == cl.NO_MODEL_SIMULATES and "in all 1 (test, DOF) cells" in c.reason
    # DTCN simulates the turn, not the zigzag: the floor stands; it simulates the zigzag: lifted
    acc.loc[(acc["method"] == "dtcn") & (acc["test"] == "turn_20"), "r2"] = 0.8
    c = cl.overshoot_best({"table7_overshoot": osa, "table6_accuracy": acc})
    assert c.verdict == cl.NO_MODEL_SIMULATES
    acc.loc[(acc["method"] == "dtcn") & (acc["test"] == "hzz_10_10"), "r2"] = 0.8
    assert cl.overshoot_best({"table7_overshoot": osa, "table6_accuracy": acc}).verdict == cl.HOLDS
    assert cl.overshoot_best({"table7_overshoot": osa}).verdict == cl.HOLDS  # no Table 6: no floor


# -- ours: the hybrid ----------------------------------------------------------------------------
def test_the_hybrid_claim_holds_where_it_beats_both_in_most_cells():
    table = _accuracy({"hybrid": lambda s: 0.008 + 0.001 * s, "mechanistic": 0.012,
                       "dbo-dtcn": 0.02, "svr": 0.03}, seeds=[0, 1, 2], once=("mechanistic",))
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": table})
    assert c.verdict == cl.HOLDS and c.key == "hybrid"
    assert c.paper == "(ours, not the paper's)" and "majority of the cells" in c.rule
    assert "RMSE 25% below the mechanistic model's (median;" in c.ours
    assert "55% below DBO-DTCN's" in c.ours and "over 3 seeds" in c.ours
    assert c.reason == "the hybrid is below both in 3 of 3 cells"


def test_the_hybrid_claim_fails_without_a_majority_or_a_positive_median():
    # below both in one cell of three only, though far below there
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": _accuracy(
        {"hybrid": [0.001, 0.02, 0.02], "mechanistic": 0.015, "dbo-dtcn": 0.03})})
    assert c.verdict == cl.FAILS and "below both in 1 of 3 cells" in c.reason
    # below both in two of three cells, but the median reduction against DBO-DTCN is not positive
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": _accuracy(
        {"hybrid": [0.0099, 0.0099, 0.05], "mechanistic": [0.0100, 0.0100, 0.06],
         "dbo-dtcn": [0.0100, 0.0090, 0.01]})})
    assert c.verdict == cl.FAILS and "not positive against DBO-DTCN's" in c.reason
    # a hybrid run stopped early loses its cells
    stopped = _accuracy({"hybrid": 0.001, "mechanistic": 0.015, "dbo-dtcn": 0.03})
    stopped.loc[(stopped["method"] == "hybrid") & (stopped["test"] != "turn_20"), "stop_step"] = 9
    assert cl.hybrid_beats_physics_and_dbo({"table6_accuracy": stopped}).verdict == cl.FAILS


def test_the_hybrid_claim_is_not_comparable_without_a_hybrid_and_floored_without_a_simulation():
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": _accuracy(
        {"mechanistic": 0.015, "dbo-dtcn": 0.03})})
    assert c.verdict == cl.NOT_COMPARABLE and c.reason == "no hybrid model was trained"
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": _accuracy(
        {"hybrid": 0.01, "dbo-dtcn": 0.03})})
    assert c.verdict == cl.NOT_COMPARABLE and "free-running rows of mechanistic" in c.reason
    c = cl.hybrid_beats_physics_and_dbo({"table6_accuracy": _accuracy(
        {"hybrid": 0.01, "mechanistic": 0.015, "dbo-dtcn": 0.03}, r2=-0.2)})
    assert c.verdict == cl.NO_MODEL_SIMULATES and "by the rule alone: holds" in c.reason
