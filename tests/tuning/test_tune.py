"""The tune stage: budget, resume after SIGKILL, MLflow layout, collected outputs, bad config."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mlflow
import optuna
import pandas as pd
import pytest
from optuna.trial import TrialState

from auvid.config import ConfigError, compose
from auvid.stages import tune
from auvid.tuning.hpo import OVER_BUDGET, counted, open_storage, wait_for

HERE = Path(__file__).parent
BASE = ["tune.dofs=[u,v]", "tune.samplers=[dbo,random]", "tune.n_trials=4", "tune.heartbeat_s=1"]


def _study(cfg, sampler, dof):
    t = tune.settings(cfg)
    study, _ = tune.open_study(cfg, t, sampler, dof, tune.config_key(cfg, t))
    return study


def test_studies_reach_budget_resume_idle_and_collect(study_dir):
    sys.path.insert(0, str(HERE))
    from tune_worker import main

    main(0.0, BASE)
    cfg = compose(BASE)
    snapshot = {}
    for s in ("dbo", "random"):
        for d in ("u", "v"):
            study = _study(cfg, s, d)
            assert counted(study) == 4
            snapshot[(s, d)] = [(t.number, t.params, t.value) for t in study.trials]
    main(0.0, BASE)  # everything at budget: a rerun adds nothing and changes nothing
    for (s, d), before in snapshot.items():
        assert [(t.number, t.params, t.value) for t in _study(cfg, s, d).trials] == before

    tune.collect(cfg, tune.settings(cfg))
    hpo = pd.read_csv("reports/tables/sampler_hpo.csv")
    assert set(zip(hpo.sampler, hpo.dof, strict=True)) == {(s, d) for s in ("dbo", "random") for d in "uv"}
    assert (hpo.trials == 4).all()
    t5 = pd.read_csv("reports/tables/table5_hyperparameters.csv")
    assert list(t5.dof) == ["u", "v"] and {"paper_lr", "paper_neurons"} <= set(t5.columns)
    tuned = json.loads(Path("data/tuned/hyperparameters.json").read_text())
    best_u = _study(cfg, "dbo", "u")
    assert tuned["u"]["sampler"] == "dbo" and tuned["u"]["val_rmse"] == pytest.approx(best_u.best_value)
    assert tuned["u"]["neurons"] == best_u.best_params["neurons"]
    assert Path("reports/figures/tuning/hpo_convergence_u.png").stat().st_size > 0

    client = mlflow.MlflowClient()
    exp = client.get_experiment_by_name(cfg.study_name)
    parents = client.search_runs([exp.experiment_id], "tags.role = 'study'")
    assert len(parents) == 4  # one per (sampler, dof), reused by the rerun
    p = [r for r in parents if r.data.tags["sampler"] == "dbo" and r.data.tags["dof"] == "u"][0]
    children = client.search_runs([exp.experiment_id], f"tags.mlflow.parentRunId = '{p.info.run_id}'")
    assert len(children) == 4 and all("lr" in c.data.params for c in children)
    steps = client.get_metric_history(p.info.run_id, "best_value")
    assert sorted(m.step for m in steps) == [0, 1, 2, 3]  # step = trial number (any finish order)
    assert min(m.value for m in steps) == pytest.approx(best_u.best_value)


def test_sigkill_mid_study_then_resume_loses_and_repeats_nothing(study_dir):
    overrides = ["tune.dofs=[u]", "tune.samplers=[dbo]", "tune.n_trials=10", "tune.heartbeat_s=1"]
    cmd = [sys.executable, str(HERE / "tune_worker.py"), "0.4", *overrides]
    proc = subprocess.Popen(cmd, env=os.environ | {"PYTHONUNBUFFERED": "1"})
    cfg = compose(overrides)
    t = tune.settings(cfg)
    db = Path(cfg.paths.studies) / "tune-u-dbo.db"
    try:
        assert wait_for(db.exists, 120)

        def enough():
            try:
                return counted(_study(cfg, "dbo", "u")) >= 3
            except Exception:  # the worker is still creating the study
                return False
        assert wait_for(enough, 180)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    study = _study(cfg, "dbo", "u")
    before = {x.number: (x.params, x.value) for x in study.trials if x.state == TrialState.COMPLETE}
    n_before = counted(study)
    assert 3 <= n_before < 10
    time.sleep(3)  # past the heartbeat grace period: the orphan is stale now
    subprocess.run([sys.executable, str(HERE / "tune_worker.py"), "0.0", *overrides], check=True,
                   timeout=300)
    study = optuna.load_study(study_name=study.study_name,
                              storage=open_storage(f"sqlite:///{db.resolve()}"))
    after = study.trials
    assert counted(study) == 10
    assert [x.number for x in after] == list(range(len(after)))  # no gap, no duplicate
    assert all(x.state != TrialState.RUNNING for x in after)
    for number, (params, value) in before.items():  # finished trials untouched, not rerun
        assert (after[number].params, after[number].value) == (params, value)
    # a trial started past the budget (the orphans were counted only once failed) is flagged
    assert len([x for x in after if not x.user_attrs.get(OVER_BUDGET)]) == 10
    del t


def test_bad_config_is_named(study_dir):
    with pytest.raises(ConfigError, match="tune.samplers"):
        tune.settings(compose(["tune.samplers=[dbo,nope]"]))
    with pytest.raises(ConfigError, match="tune.space.lr"):
        tune.settings(compose(["tune.space.lr.low=0.1", "tune.space.lr.high=0.01"]))
    with pytest.raises(ConfigError, match="only_dof"):
        tune.settings(compose(["tune.only_dof=x"]))
    with pytest.raises(ConfigError, match="worker, collect"):
        tune.run(compose([]), "nonsense")


def test_collect_refuses_unfinished_studies(study_dir):
    cfg = compose(BASE)
    with pytest.raises(RuntimeError, match="below budget"):
        tune.collect(cfg, tune.settings(cfg))
    assert not Path("reports/tables/sampler_hpo.csv").exists()
