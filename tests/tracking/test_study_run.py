"""auvid.tracking's study runs and stage-run lookup, on a scratch SQLite MLflow store."""

from __future__ import annotations

import math

import mlflow
import pytest

from auvid import tracking
from auvid.config import compose


def _client_runs(cfg, flt: str):
    client = mlflow.MlflowClient()
    exp = client.get_experiment_by_name(cfg.study_name)
    return client.search_runs([exp.experiment_id], flt)


def test_study_run_is_shared_by_workers_with_one_nested_run_per_trial(study_dir):
    cfg = compose([])
    first = tracking.StudyRun(cfg, "tune", "s-u-dbo", run_name="tune-dbo-u",
                              tags={"sampler": "dbo", "dof": "u"}, params={"sampler": "dbo"})
    # a second worker (another process or machine) finds the same parent run by its tags
    second = tracking.StudyRun(cfg, "tune", "s-u-dbo", run_name="tune-dbo-u",
                               tags={"sampler": "dbo", "dof": "u"})
    other = tracking.StudyRun(cfg, "tune", "s-v-dbo", run_name="tune-dbo-v", tags={"dof": "v"})
    assert second.run_id == first.run_id != other.run_id

    first.log_trial(0, "COMPLETE", 0.5, {"lr": 0.01}, 1.0, best=0.5)
    second.log_trial(1, "FAIL", None, {"lr": 0.1}, 0.2, best=0.5)
    first.log_trial(2, "COMPLETE", 0.3, {"lr": 0.02}, 1.1, best=0.3)
    first.log_trial(3, "PRUNED", None, {"lr": 0.03}, 0.4, best=math.nan)  # nothing logged as best
    first.finish({"trials_counted": 4, "best_val_rmse": 0.3, "skipped": math.nan})

    parents = _client_runs(cfg, "tags.role = 'study'")
    assert len(parents) == 2
    parent = next(p for p in parents if p.info.run_id == first.run_id)
    assert parent.data.tags["stage"] == "tune" and parent.data.tags["optuna_study"] == "s-u-dbo"
    assert parent.data.params == {"sampler": "dbo"} and parent.info.status == "FINISHED"
    assert parent.data.metrics["trials_counted"] == 4 and "skipped" not in parent.data.metrics
    trials = _client_runs(cfg, f"tags.mlflow.parentRunId = '{first.run_id}'")
    by_number = {int(t.data.tags["trial_number"]): t for t in trials}
    assert sorted(by_number) == [0, 1, 2, 3]
    assert by_number[0].info.status == "FINISHED" and by_number[1].info.status == "FAILED"
    assert by_number[2].data.metrics["value"] == pytest.approx(0.3)
    assert "value" not in by_number[1].data.metrics and by_number[1].data.params == {"lr": "0.1"}
    history = mlflow.MlflowClient().get_metric_history(first.run_id, "best_value")
    assert sorted((m.step, m.value) for m in history) == [(0, 0.5), (1, 0.5), (2, 0.3)]


def test_latest_stage_runs_skips_nested_runs_and_older_runs(study_dir):
    cfg = compose([])
    assert tracking.latest_stage_runs(cfg) == (None, [])
    with tracking.stage_run(cfg, "simulate"):
        tracking.log_metrics({"ok": 1.0, "bad": math.inf})
    with tracking.stage_run(cfg, "simulate") as newer:
        tracking.log_param("note", "x" * 600)
        with tracking.stage_run(cfg, "simulate-part", nested=True):
            pass
    experiment_id, stages = tracking.latest_stage_runs(cfg)
    assert experiment_id is not None
    assert [s["stage"] for s in stages] == ["simulate"]
    assert stages[0]["run_id"] == newer.info.run_id and stages[0]["status"] == "FINISHED"
    run = mlflow.get_run(newer.info.run_id)
    assert len(run.data.params["note"]) == 500
    older = [r for r in _client_runs(cfg, "tags.stage = 'simulate'") if r.info.run_id != newer.info.run_id]
    assert older[0].data.metrics["ok"] == 1.0 and "bad" not in older[0].data.metrics
