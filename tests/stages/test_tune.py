"""``auvid tune``: every (sampler, DOF, seed) study to budget in one process, the MLflow layout,
the collected tables and tuned values, bad config named, the DTCN objective (resuming after a
SIGKILL: ``test_tune_resume.py``)."""

from __future__ import annotations

import json
from pathlib import Path

import mlflow
import pandas as pd
import pytest
from synthetic import TINY, one_torch_thread  # noqa: F401 (autouse fixture)
from tune_worker import bowl, main

from auvid.config import ConfigError, compose
from auvid.stages import tune
from auvid.tuning import matrix
from auvid.tuning.hpo import counted

BASE = ["tune.dofs=[u,v]", "tune.samplers=[dbo,random]", "tune.n_trials=4", "tune.heartbeat_s=1",
        "train.seeds=[0,1]"]


@pytest.fixture
def study(tiny_study, shared_mlflow, request):
    """The tiny study with this folder's MLflow store (its schema made once) and an experiment
    of its own: the ``study_name`` override to pass."""
    return f"study_name={request.node.name.removeprefix('test_')[:24]}"


def trials(handles) -> dict:
    return {h.study.study_name: [(x.number, x.state.name, x.params, x.value)
                                 for x in h.study.get_trials(deepcopy=False)] for h in handles}


def runs(cfg, flt: str):
    client = mlflow.MlflowClient()
    exp = client.get_experiment_by_name(cfg.study_name)
    return client.search_runs([exp.experiment_id], flt)


def test_studies_reach_budget_resume_idle_and_collect(study):
    cfg, t, handles = main(0.0, [*BASE, study])
    assert len(handles) == 8  # 2 samplers x 2 DOFs x 2 seeds
    assert {(h.sampler, h.dof, h.seed) for h in handles} == {
        (s, d, seed) for s in ("dbo", "random") for d in "uv" for seed in (0, 1)}
    assert all(counted(h.study) == 4 for h in handles)
    before = trials(handles)
    _, _, again = main(0.0, [*BASE, study])  # at budget: a rerun adds nothing and changes nothing
    assert trials(again) == before

    tune.collect(cfg, t, again)
    hpo = pd.read_csv("reports/tables/sampler_hpo.csv")
    assert len(hpo) == 8 and (hpo.trials == 4).all() and set(hpo.seed) == {0, 1}
    t5 = pd.read_csv("reports/tables/table5_hyperparameters.csv")
    assert sorted(zip(t5.dof, t5.seed, strict=True)) == [("u", 0), ("u", 1), ("v", 0), ("v", 1)]
    assert {"paper_lr", "paper_neurons"} <= set(t5.columns)
    ranks = pd.read_csv("reports/tables/sampler_hpo_ranks.csv")
    assert {"friedman_p", "wilcoxon_p_vs_reference"} <= set(ranks.columns)
    summary = pd.read_csv("reports/tables/sampler_hpo_summary.csv")
    assert (summary.seeds == 2).all()
    tuned_file = Path("data/tuned/hyperparameters.json")
    tuned = json.loads(tuned_file.read_text())
    dbo = {(h.dof, h.seed): h.study for h in again if h.sampler == "dbo"}
    assert set(tuned) == {"0", "1"}
    for (dof, seed), study in dbo.items():
        entry = tuned[str(seed)][dof]
        assert entry["sampler"] == "dbo" and entry["value"] == pytest.approx(study.best_value)
        assert entry["value"] == pytest.approx(bowl(study.best_params, dof))
    # what train reads back: the best hyperparameters per seed and DOF
    from auvid.models.identify import read_tuned

    back = read_tuned(tuned_file, [0, 1], ["u", "v"])
    assert back[1]["v"] == dbo[("v", 1)].best_params
    assert Path("reports/figures/tuning/hpo_convergence_u.png").stat().st_size > 0
    metrics = json.loads(Path("reports/metrics/tune.json").read_text())
    assert "best_median.dbo.u" in metrics and "mean_rank.random" in metrics

    # MLflow: one run per study (found again by the rerun), trials as metrics with step = number
    studies = runs(cfg, "tags.role = 'study'")
    assert len(studies) == 8 and all(r.info.status == "FINISHED" for r in studies)
    client = mlflow.MlflowClient()
    for run in studies:
        tags = run.data.tags
        study = next(h.study for h in again if h.study.study_name == tags["optuna_study"])
        assert (tags["sampler"], tags["dof"], tags["seed"]) == (
            study.user_attrs["sampler"], study.user_attrs["dof"], str(study.user_attrs["seed"]))
        values = client.get_metric_history(run.info.run_id, "value")
        assert sorted(m.step for m in values) == [0, 1, 2, 3]  # not logged twice by the rerun
        assert {m.step: m.value for m in values} == {x.number: pytest.approx(x.value)
                                                     for x in study.trials}
        best = client.get_metric_history(run.info.run_id, "best_value")
        assert min(m.value for m in best) == pytest.approx(study.best_value)
        lr = client.get_metric_history(run.info.run_id, "param.lr")
        assert sorted((m.step, m.value) for m in lr) == [(x.number, pytest.approx(x.params["lr"]))
                                                         for x in study.trials]
    # the convergence summaries: one run per (sampler, DOF), under the collect stage run
    (collect_run,) = runs(cfg, "tags.stage = 'tune-collect'")
    summaries = runs(cfg, "tags.role = 'summary'")
    assert sorted((r.data.tags["sampler"], r.data.tags["dof"]) for r in summaries) == [
        ("dbo", "u"), ("dbo", "v"), ("random", "u"), ("random", "v")]
    assert all(r.data.tags.get("mlflow.parentRunId") == collect_run.info.run_id for r in summaries)
    med = client.get_metric_history(summaries[0].info.run_id, "best_median")
    assert sorted(m.step for m in med) == [0, 1, 2, 3]


def test_bad_config_is_named(tiny_study):
    with pytest.raises(ValueError, match="tune.samplers.*'nope'"):
        matrix.tune_job(compose(["tune.samplers=[dbo,nope]"]))
    with pytest.raises(ValueError, match="tune.space.lr: low=0.1 must be below high=0.01"):
        matrix.tune_job(compose(["tune.space.lr.low=0.1", "tune.space.lr.high=0.01"]))
    with pytest.raises(ValueError, match="tune.only_dof='x'"):
        matrix.tune_job(compose(["tune.only_dof=x"]))
    with pytest.raises(ValueError, match="tune.objective.horizon"):
        matrix.tune_job(compose(["tune.objective.horizon=0"]))
    with pytest.raises(ConfigError, match="worker, collect"):
        tune.run(compose([]), "nonsense")


def test_collect_refuses_unfinished_studies(study):
    one = ["tune.dofs=[u]", "tune.samplers=[dbo]", "train.seeds=[0]", "tune.n_trials=4", study]
    main(0.0, [*one, "tune.n_trials=2"])
    cfg = compose(one)
    job = matrix.tune_job(cfg)
    handles = matrix.open_studies(job)  # the same studies, budget now 4
    with pytest.raises(RuntimeError, match=r"below budget: dbo/u/seed 0 \(2/4\)"):
        matrix.collect(job, handles)
    assert not Path("reports/tables/sampler_hpo.csv").exists()
    assert not Path("data/tuned/hyperparameters.json").exists()


def test_tune_stage_with_the_dtcn_objective(study):
    """The smoke profile's tuning (1 DOF, DBO, 3 one-epoch trials) with the real objective."""
    cfg = compose([*TINY, "train.seeds=[0,1]", "tune.objective.kind=multi_step",
                   "tune.objective.holdout=[]", "tune.objective.horizon=10", study])
    tune.run(cfg)
    tuned = json.loads(Path("data/tuned/hyperparameters.json").read_text())
    assert set(tuned) == {"0", "1"} and set(tuned["0"]) == {"u"}
    entry = tuned["1"]["u"]
    assert entry["objective"] == "multi_step" and 0 < entry["value"] < 10
    assert entry["one_step_rmse"] > 0  # the trial's one-step RMSE, recorded beside its score
    hpo = pd.read_csv("reports/tables/sampler_hpo.csv")
    assert (hpo.trials == 3).all() and (hpo.failed == 0).all()


def test_tune_stage_with_a_successive_halving_schedule(study):
    """Three rungs on the tiny study: the tables compare samplers on the last rung's scores with
    the proxy rungs and the budget beside them; MLflow has each trial's rung scores."""
    cfg = compose([*TINY, "train.seeds=[0]", "tune.dofs=[u]", "tune.samplers=[dbo,random]",
                   "tune.n_trials=8", "tune.objective.holdout=[]",
                   "tune.rungs=[{epochs:1,window_stride:32},{epochs:1,window_stride:null},"
                   "{epochs:null,window_stride:null}]", "tune.reduction=2", study])
    tune.run(cfg)
    hpo = pd.read_csv("reports/tables/sampler_hpo.csv")
    assert (hpo.trials == 8).all() and (hpo.failed == 0).all()
    assert ((hpo.trials_rung0 == 8) & (hpo.trials_rung1 < 8) & (hpo.trials_rung2 >= 1)).all()
    assert (hpo.pruned + hpo.complete == 8).all() and (hpo.complete == hpo.trials_rung2).all()
    assert (hpo.best_value == hpo.best_rung2).all()  # the last rung's best is the study's best
    assert (hpo.budget < 8).all() and (hpo.budget >= hpo.trials_rung2).all()
    curves = pd.read_csv("reports/tables/tuning_curves.csv")
    assert curves.groupby(["sampler", "seed"]).budget.max().tolist() == hpo.budget.tolist()
    tuned = json.loads(Path("data/tuned/hyperparameters.json").read_text())
    assert tuned["0"]["u"]["value"] == hpo[hpo.sampler == "dbo"].best_value.item()
    (run,) = runs(cfg, "tags.sampler = 'dbo' and tags.role = 'study'")
    client = mlflow.MlflowClient()
    assert len(client.get_metric_history(run.info.run_id, "rung0.value")) == 8
    assert 1 <= len(client.get_metric_history(run.info.run_id, "rung2.value")) < 8
