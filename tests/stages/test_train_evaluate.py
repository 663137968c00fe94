"""``auvid train`` then ``auvid evaluate`` end to end on the tiny dataset with two seeds: the
models/ layout, the summary and Table 6 per seed, the registry, the plant without MLflow."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from synthetic import one_torch_thread, tiny_cfg  # noqa: F401 (autouse fixture)

DOFS = ["u", "v", "w", "p", "q", "r"]
# a wide envelope (data range +- 5 ranges): 1-epoch DTCNs then finish some free runs
FAST = ["train.seeds=[0,1]", "train.peers=[]", "train.epochs=1", "train.envelope_margin=5", "train.mirror=[dtcn]",
        "train.baselines=[persistence,arx,mechanistic]", "evaluate.figures=false",
        "evaluate.methods=[dbo-dtcn,dtcn,dtcn+mirror,persistence,arx,mechanistic]"]
DTCNS = ["dtcn", "dtcn+mirror"]


@pytest.fixture
def study(tiny_study, shared_mlflow, request):
    """The tiny study with this folder's MLflow store and an experiment of its own."""
    return f"study_name={request.node.name.removeprefix('test_')[:24]}"


def test_train_then_evaluate_two_seeds(study):
    from mlflow import MlflowClient

    from auvid.models.ensemble import load_dtcn, load_ensemble
    from auvid.stages import evaluate, train

    cfg = tiny_cfg([*FAST, study])
    with pytest.warns(UserWarning, match="no DBO-DTCN"):
        train.run(cfg)
    models = Path("models")
    meta = json.loads((models / "manifest.json").read_text())
    assert set(meta["methods"]) == {*DTCNS, "persistence", "arx", "mechanistic"}
    assert meta["seeds"] == [0, 1] and meta["data_hash"] and meta["dofs"] == DOFS
    # the mirror images: their own method, trained on their own scaling
    assert meta["methods"]["dtcn+mirror"]["data"] == "+mirror"
    assert meta["datasets"]["+mirror"]["scaler"] != meta["datasets"]["plain"]["scaler"]
    for seed in (0, 1):
        for d in DOFS:
            for method in DTCNS:
                info = json.loads((models / f"{method}/s{seed}/{d}/model.json").read_text())
                assert info["seed"] == seed and info["dof"] == d and info["epochs"] == 1
                assert info["method"] == method
                assert not [k for k in info if "wall" in k]  # timings: train_summary.csv only
            assert (models / f"arx/s{seed}/{d}.joblib").is_file()
    assert (models / "mechanistic/coefficients.json").is_file()
    w0 = load_dtcn(models / "dtcn/s0/u")[0].state_dict()
    w1 = load_dtcn(models / "dtcn/s1/u")[0].state_dict()
    assert not torch.equal(w0["head.weight"], w1["head.weight"])  # the seeds differ

    summary = pd.read_csv("reports/tables/train_summary.csv")
    dtcn = summary[summary.method == "dtcn"]
    assert sorted(zip(dtcn.seed, dtcn.dof, strict=True)) == [(s, d) for s in (0, 1) for d in sorted(DOFS)]
    assert dtcn.es_rmse.notna().all() and dtcn.es_rmse_target.notna().all()
    assert (dtcn.wall_s > 0).all()
    assert not dtcn.tuned.any() and (dtcn.simulation_mode == "none").all()
    assert sorted(summary[summary.method == "arx"].seed.unique()) == [0, 1]
    assert summary[summary.method == "persistence"].seed.isna().all()

    # the registry: one model per DOF, one version per (method, seed)
    client = MlflowClient()
    name = f"{cfg.study_name}-dtcn-r"
    versions = client.search_model_versions(f"name = '{name}'")
    assert sorted((v.tags["method"], v.tags["seed"]) for v in versions) == [
        (m, s) for m in DTCNS for s in ("0", "1")]
    # each epoch's per-model losses went to the stage's run as they happened: before the
    # per-model runs that are logged once training is over
    exp = client.get_experiment_by_name(str(cfg.study_name))
    runs = client.search_runs([exp.experiment_id], "tags.stage = 'train'")
    stage = [r for r in runs if "mlflow.parentRunId" not in r.data.tags][0]
    first_child = min(r.info.start_time for r in runs if "mlflow.parentRunId" in r.data.tags)
    for method in DTCNS:
        for seed in (0, 1):
            for d in DOFS:
                for kind in ("val_loss", "train_loss"):
                    key = f"{kind}.{method.replace('+', '_')}.s{seed}.{d}"
                    hist = client.get_metric_history(stage.info.run_id, key)
                    assert [m.step for m in hist] == [0], key  # one epoch
                    assert np.isfinite(hist[0].value) and hist[0].timestamp <= first_child
    # the plant of seed 1 loads without MLflow (files only) and steps a batch
    plant = load_ensemble(models, "dtcn", seed=1)
    for m, d in zip(plant.predictor.models, DOFS, strict=True):
        ref = load_dtcn(models / f"dtcn/s1/{d}")[0].state_dict()
        assert all(torch.equal(t, ref[k]) for k, t in m.state_dict().items())
    state = np.zeros((2, 12))
    state[:, 0] = 1.5
    plant.reset(state)
    assert plant.step(np.zeros((2, 2))).shape == (2, 12)
    with pytest.raises(FileNotFoundError, match=r"'dbo-dtcn' was not trained.*`auvid tune`"):
        load_ensemble(models, "dbo-dtcn")

    evaluate.run(cfg)
    tables = Path("reports/tables")
    acc = pd.read_csv(tables / "table6_accuracy.csv")
    assert set(acc.method) == {*DTCNS, "persistence", "arx", "mechanistic", "truth-ceiling"}
    assert set(acc.reference) == {"denoised", "truth"} and set(acc.test) == {
        "hzz_10_10", "vzz_10_10", "turn_20"}
    for method in DTCNS:
        d = acc[acc.method == method]
        for mode in ("one-step", "free-running"):  # every seed, test, DOF and reference
            assert len(d[(d["mode"] == mode)]) == 2 * 3 * 6 * 2
            assert set(d[d["mode"] == mode].seed) == {0, 1}
    assert set(acc[acc.method == "arx"].seed) == {0, 1}
    assert acc[acc.method == "mechanistic"].seed.isna().all()
    assert acc.smape.dropna().between(0, 200).all()
    ceiling = acc[acc.method == "truth-ceiling"]  # the truth against the denoised data
    assert set(ceiling.reference) == {"denoised"} and np.allclose(ceiling.rmse, 0.0)
    t6 = pd.read_csv(tables / "table6_summary.csv")
    t6d = t6[t6.method == "dtcn"]
    assert (t6d[t6d["mode"] == "one-step"].seeds == 2).all()
    # seeds with a complete free run, and the stopped runs beside them: 2 seeds x 3 tests in all
    free = t6d[t6d["mode"] == "free-running"]
    assert ((free.seeds == 2) | (free.stopped > 0)).all() and (free.stopped <= 6).all()
    assert "not trained" in t6[t6.method == "dbo-dtcn"].note.iloc[0]
    osa = pd.read_csv(tables / "table7_overshoot.csv")
    assert set(osa[osa.method == "dtcn"].seed) == {0, 1}
    assert {"data (denoised)", "truth"} <= set(osa.method)
    metrics = json.loads(Path("reports/metrics/evaluate.json").read_text())
    assert metrics["main_method"] == "dtcn" and metrics["not_trained"] == ["dbo-dtcn"]
    assert "free_running_r2" in metrics["against_truth"]

    # the champion alias: per DOF the version of the best free-running score
    from mlflow.exceptions import MlflowException

    score = pd.read_csv(tables / "free_running_score.csv")
    champions = 0
    for dof in DOFS:
        s = score[(score.dof == dof) & score.method.isin(DTCNS)].sort_values(
            ["score", "method", "seed"])
        name = f"{cfg.study_name}-dtcn-{dof}"
        if np.isfinite(s.score.iloc[0]):
            mv = client.get_model_version_by_alias(name, "champion")
            assert (mv.tags["method"], int(mv.tags["seed"])) == (s.method.iloc[0],
                                                                 int(s.seed.iloc[0]))
            champions += 1
        else:  # every seed's free run stopped: no champion rather than a broken one
            with pytest.raises(MlflowException, match="alias champion not found"):
                client.get_model_version_by_alias(name, "champion")
    assert champions > 0


def test_tuned_values_of_some_seeds_train_the_dbo_dtcn(study):
    from auvid.stages import train

    tuned = {"0": {d: {"lr": 2e-3, "weight_decay": 2e-4, "neurons": 5, "keys": 2, "value": 0.8,
                       "sampler": "dbo"} for d in DOFS}}
    Path("data/tuned").mkdir(parents=True)
    Path("data/tuned/hyperparameters.json").write_text(json.dumps(tuned))
    cfg = tiny_cfg([*FAST, "train.baselines=[persistence]", "train.registry.register=false",
                    "train.mirror=[]", "evaluate.methods=[dbo-dtcn,dtcn+mirror,persistence]",
                    "evaluate.modes=[one-step]", study])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        train.run(cfg)
    assert any("no tuned hyperparameters for seed 1 DOF u" in str(w.message) for w in caught)
    s0 = json.loads(Path("models/dbo-dtcn/s0/q/model.json").read_text())
    s1 = json.loads(Path("models/dbo-dtcn/s1/q/model.json").read_text())
    assert s0["hparams"]["neurons"] == 5 and s0["config"]["keys"] == 2
    assert s1["hparams"] == s0["hparams"] | {"lr": 1e-3, "weight_decay": 1e-4, "neurons": 6,
                                             "keys": 3}  # untuned: conf/model (tiny)
    summary = pd.read_csv("reports/tables/train_summary.csv")
    dbo = summary[summary.method == "dbo-dtcn"]
    assert dict(zip(dbo.seed, dbo.tuned, strict=False)) == {0: True, 1: False}
    meta = json.loads(Path("models/manifest.json").read_text())
    assert meta["methods"]["dbo-dtcn"]["tuned"] and meta["methods"]["dbo-dtcn"]["seeds"] == [0, 1]
    assert "dtcn+mirror" not in meta["methods"]

    from auvid.stages import evaluate

    evaluate.run(cfg)
    acc = pd.read_csv("reports/tables/table6_accuracy.csv")
    assert set(acc[acc.method == "dbo-dtcn"].seed) == {0, 1}
    t6 = pd.read_csv("reports/tables/table6_summary.csv")
    assert t6[t6.method == "dtcn+mirror"].note.iloc[0] == "not trained: not in train.mirror"
    metrics = json.loads(Path("reports/metrics/evaluate.json").read_text())
    assert metrics["main_method"] == "dbo-dtcn" and metrics["not_trained"] == ["dtcn+mirror"]


def test_a_malformed_tuned_entry_is_named_and_nothing_is_written(study):
    from auvid.stages import train

    Path("data/tuned").mkdir(parents=True)
    Path("data/tuned/hyperparameters.json").write_text(json.dumps({"0": {"u": {"lr": 1e-3}}}))
    with pytest.raises(ValueError, match=r"hyperparameters.json seed 0 DOF u.*miss \['weight_decay'"):
        train.run(tiny_cfg([*FAST, study]))
    assert not Path("models").exists()
    Path("data/tuned/hyperparameters.json").write_text("{not json")
    with pytest.raises(ValueError, match="hyperparameters.json: malformed"):
        train.run(tiny_cfg([*FAST, study]))
