"""``auvid train`` and ``auvid evaluate`` end to end on a tiny dataset, MLflow in a scratch store."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from synthetic import tiny_cfg

FAST = ["train.baselines=[persistence,arx,mechanistic]", "evaluate.figures=false",
        "evaluate.methods=[dbo-dtcn,dtcn,persistence,arx,mechanistic]"]


def test_train_then_evaluate(tiny_study):
    from mlflow import MlflowClient

    from auvid.models.ensemble import load_ensemble
    from auvid.stages import evaluate, train

    cfg = tiny_cfg([*FAST, "train.max_epochs=1"])
    with pytest.warns(UserWarning, match="no DBO-DTCN"):
        train.run(cfg)
    meta = json.loads((tiny_study / "models" / "manifest.json").read_text())
    assert set(meta["methods"]) == {"dtcn", "persistence", "arx", "mechanistic"}
    assert meta["data_hash"]
    for d in "uvwpqr":
        assert (tiny_study / "models" / "dtcn" / d / "weights.pt").is_file()
    # the registry has one model per DOF with the alias on a version
    client = MlflowClient()
    mv = client.get_model_version_by_alias("auvid-dtcn-r", "champion")
    assert mv.tags.get("method") == "dtcn"
    # the plant loads without MLflow and steps a batch
    plant = load_ensemble(tiny_study / "models", "dtcn")
    state = np.zeros((2, 12))
    state[:, 0] = 1.5
    plant.reset(state)
    assert plant.step(np.zeros((2, 2))).shape == (2, 12)
    with pytest.raises(FileNotFoundError, match="dbo-dtcn"):
        load_ensemble(tiny_study / "models", "dbo-dtcn")

    summary = pd.read_csv(tiny_study / "reports/tables/train_summary.csv")
    dtcn = summary[summary.method == "dtcn"]
    # every row's es_rmse is the one-step RMSE of the next state (comparable across methods)
    assert dtcn.es_rmse.notna().all() and dtcn.es_rmse_target.notna().all()
    assert summary[summary.method == "persistence"].es_rmse_target.isna().all()

    evaluate.run(cfg)
    acc = pd.read_csv(tiny_study / "reports/tables/table6_accuracy.csv")
    assert list(acc.columns[:7]) == ["method", "mode", "test", "dof", "rmse", "r2", "smape"]
    assert set(acc.method) == {"dtcn", "persistence", "arx", "mechanistic", "truth-ceiling"}
    # scored against both references; the truth's own free run only against the noisy one (here
    # the "denoised" set is the truth itself, so the ceiling is a perfect score)
    assert set(acc.reference) == {"denoised", "truth"}
    ceiling = acc[acc.method == "truth-ceiling"]
    assert set(ceiling.reference) == {"denoised"} and set(ceiling["mode"]) == {"free-running"}
    assert np.allclose(ceiling.rmse, 0.0)
    both = acc[(acc.method == "dtcn") & (acc["mode"] == "free-running")]
    assert len(both[both.reference == "truth"]) == len(both[both.reference == "denoised"])
    assert set(acc["mode"]) == {"one-step", "free-running"}
    assert set(acc.test) == {"hzz_10_10", "vzz_10_10", "turn_20"}
    assert acc.smape.dropna().between(0, 200).all()
    summary = pd.read_csv(tiny_study / "reports/tables/table6_summary.csv")
    note = summary[summary.method == "dbo-dtcn"].note.iloc[0]
    assert "not trained" in note
    osa = pd.read_csv(tiny_study / "reports/tables/table7_overshoot.csv")
    assert {"data (denoised)", "dtcn"} <= set(osa.method)
    metrics = json.loads((tiny_study / "reports/metrics/evaluate.json").read_text())
    assert metrics["main_method"] == "dtcn" and "dbo-dtcn" in metrics["not_trained"]
    assert metrics["reference"] == "denoised" and "free_running_r2" in metrics["against_truth"]


@pytest.mark.slow
@pytest.mark.slow  # 12 DTCNs logged to MLflow: ~60 s while log_model exports pt2 (see report)
def test_tuned_values_train_the_dbo_dtcn(tiny_study):
    from auvid.stages import train

    tuned = {d: {"lr": 2e-3, "weight_decay": 2e-4, "neurons": 5, "keys": 2, "val_rmse": 0.1,
                 "sampler": "dbo", "study": f"dbo-{d}"} for d in "uvwpqr"}
    (tiny_study / "data/tuned").mkdir(parents=True)
    (tiny_study / "data/tuned/hyperparameters.json").write_text(json.dumps(tuned))
    train.run(tiny_cfg(["train.baselines=[persistence]"]))
    info = json.loads((tiny_study / "models/dbo-dtcn/q/model.json").read_text())
    assert info["hparams"]["neurons"] == 5 and info["config"]["keys"] == 2


def test_tuned_entry_missing_a_value_is_a_clear_error(tiny_study):
    from auvid.config import ConfigError
    from auvid.stages import train

    (tiny_study / "data/tuned").mkdir(parents=True)
    (tiny_study / "data/tuned/hyperparameters.json").write_text(json.dumps({"u": {"lr": 1e-3}}))
    with pytest.raises(ConfigError, match=r"hyperparameters.json.*'u' lack \['weight_decay'"):
        train.run(tiny_cfg())
    assert not (tiny_study / "models").exists()
