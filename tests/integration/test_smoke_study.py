"""The smoke profile of the whole study through DVC, in a scratch clone of the working tree.

Runs `dvc repro` of every stage, checks the tables, metrics, plots and report; then follows the
README's "Your own data" walkthrough (import a folder of logs, `dvc add`, select it in conf/, `dvc
repro`: a new denoised dataset version, retrained models, a new report, the old version still
reachable through git + DVC, which reruns denoise and everything downstream of it, nothing upstream);
then changes one evaluate parameter with `dvc exp run -S` and checks that exactly evaluate and the
report reran.
One test, so the walkthrough and the experiment share the first `dvc repro`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest
import yaml

from .conftest import run, study_env

pytestmark = pytest.mark.integration

TABLES = ["table1_denoise.csv", "table5_hyperparameters.csv", "sampler_hpo.csv",
          "sampler_benchmark.csv", "table6_accuracy.csv", "table7_overshoot.csv",
          "table8_planning.csv", "table9_waypoints.csv", "following_errors.csv"]
UPSTREAM_OF_DENOISE = {"simulate", "plan", "benchmark-samplers"}
DOWNSTREAM_OF_DENOISE = {"denoise", "tune", "train", "evaluate", "follow", "report"}


def stages_run(log: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", log))


def lock_md5(work: Path, stage: str, path: str) -> str:
    """The DVC hash of one output in the working tree's dvc.lock."""
    lock = yaml.safe_load((work / "dvc.lock").read_text())
    return next(o["md5"] for o in lock["stages"][stage]["outs"] if o["path"] == path)


# README "Your own data": log columns and units of the example mapping
COLUMNS = {"t": "time", "u": "surge", "v": "sway", "w": "heave", "r": "yaw_rate", "psi": "heading",
           "delta1": "rudder"}
UNITS = {"t": ("ms", 1e3), "psi": ("deg", 180 / 3.141592653589793),
         "delta1": ("deg", 180 / 3.141592653589793), "u": ("kn", 1 / 0.514444)}


# a smaller campaign than the simulated one (fewer and shorter turns): a new dataset, less to train
LOGS = ["hzz_m10_m10", "hzz_20_20", "vzz_10_5", "vzz_20_10", "turn_m10", "turn_15",
        "hzz_10_10", "vzz_10_10", "turn_20"]


def export_logs(dataset: Path, logs: Path) -> dict:
    """Simulated tests as CSV logs with renamed columns and other units; the `tests:` mapping."""
    manifest = json.loads((dataset / "manifest.json").read_text())
    logs.mkdir(parents=True)
    tests = {}
    for info in (i for i in manifest["tests"] if i["name"] in LOGS):
        frame = pd.read_parquet(dataset / f"{info['name']}.parquet")
        for col, (_, factor) in UNITS.items():
            frame[col] = frame[col] * factor
        frame.rename(columns=COLUMNS).to_csv(logs / f"{info['name']}.csv", index=False)
        tests[info["name"]] = {k: info[k] for k in ("kind", "split", "rudder_deg", "check_deg")
                               if info[k] is not None}
    return tests


def own_data_walkthrough(work: Path, env: dict) -> None:
    """README "Your own data", steps 1-4, then the previous version restored with git + DVC."""
    old_denoised = lock_md5(work, "denoise", "data/denoised")
    old_models = lock_md5(work, "train", "models")
    old_manifest = (work / "data/denoised/manifest.json").read_bytes()
    # 1. a folder of logs and a mapping of their columns and units
    tests = export_logs(work / "data/raw", work / "data/logs")
    mapping = {"defaults": ["default", "_self_"], "input_dir": "data/logs",
               "columns": COLUMNS, "units": {c: u for c, (u, _) in UNITS.items()},
               "tests": tests, "figures": False}
    (work / "conf/importer/mylogs.yaml").write_text(yaml.safe_dump(mapping, sort_keys=False))
    # 2. import (every log checked) -> data/imported
    out = run(["auvid", "import", "importer=mylogs"], work, env)
    assert "[import] done in " in out and "MLflow run" in out
    assert f": {len(LOGS)} tests from data/logs -> data/imported" in out
    # 3. version it and select it (the smoke profile stays selected: `auvid compose study=smoke`)
    run(["dvc", "add", "data/imported"], work, env)
    config = work / "conf/config.yaml"
    text = config.read_text()
    assert re.search(r"^  raw: data/raw\b", text, re.M)
    config.write_text(re.sub(r"^  raw: data/raw\b", "  raw: data/imported", text, count=1, flags=re.M))
    run(["auvid", "compose", "study=smoke"], work, env)
    # 4. dvc repro: denoise and everything downstream of it on the new data, nothing else
    ran = {s.split("@")[0] for s in stages_run(run(["dvc", "repro"], work, env, timeout=1500))}
    assert DOWNSTREAM_OF_DENOISE <= ran, ran
    assert not (UPSTREAM_OF_DENOISE & ran), ran
    new_denoised = lock_md5(work, "denoise", "data/denoised")
    assert new_denoised != old_denoised  # a new dataset version ...
    assert lock_md5(work, "train", "models") != old_models  # ... retrained models ...
    denoised = json.loads((work / "data/denoised/manifest.json").read_text())
    assert denoised["vehicle"] == "imported" and sorted(t["name"] for t in denoised["tests"]) == sorted(LOGS)
    assert new_denoised.removesuffix(".dir") in (work / "reports/study.md").read_text()  # ... report
    run(["git", "add", "-A"], work, env)
    run(["git", "commit", "-qm", "study on the imported logs"], work, env)
    # the previous version stays reachable: git checkout <old commit> && dvc checkout
    run(["git", "checkout", "-q", "HEAD~1"], work, env)
    run(["dvc", "checkout"], work, env)
    assert (work / "data/denoised/manifest.json").read_bytes() == old_manifest
    assert lock_md5(work, "denoise", "data/denoised") == old_denoised
    # the restored data match the old lock (the tuning studies, kept outside git and DVC's cache,
    # do not: only their stages would run)
    assert "denoise" not in stages_run(run(["dvc", "repro", "--dry"], work, env))
    run(["git", "checkout", "-q", "main"], work, env)
    run(["dvc", "checkout"], work, env)
    assert lock_md5(work, "denoise", "data/denoised") == new_denoised


def test_smoke_study_end_to_end_new_data_then_one_parameter_reruns_only_downstream(scratch_clone):
    work, env = scratch_clone, study_env(scratch_clone)
    run(["auvid", "compose", "study=smoke"], work, env)
    first = run(["dvc", "repro"], work, env, timeout=1500)
    ran = stages_run(first)
    assert UPSTREAM_OF_DENOISE | DOWNSTREAM_OF_DENOISE <= {s.split("@")[0] for s in ran} | ran

    tables = work / "reports" / "tables"
    for name in TABLES:
        assert (tables / name).is_file(), f"{name} missing after dvc repro"
    report = (work / "reports" / "study.md").read_text()
    for heading in ("Table 1", "Table 5", "Table 6", "Table 7", "Table 8", "Table 9", "Provenance"):
        assert heading in report
    assert "dvc:data/denoised" in report  # provenance carries the dataset hash
    assert (work / "reports" / "study.html").is_file()

    metrics = json.loads(run(["dvc", "metrics", "show", "--json"], work, env))
    flat = json.dumps(metrics)
    assert "denoise.json" in flat and "evaluate.json" in flat
    run(["dvc", "plots", "show", "-o", str(work / "plots_out")], work, env)
    assert (work / "plots_out" / "index.html").is_file()

    # nothing left to do: a second repro reruns nothing
    assert not stages_run(run(["dvc", "repro"], work, env, timeout=600))

    run(["git", "add", "-A"], work, env)
    run(["git", "commit", "-qm", "smoke study results"], work, env)

    own_data_walkthrough(work, env)

    # one evaluate parameter (its figures, off in smoke): evaluate and the report rerun, nothing
    # upstream of them (the walkthrough above already reran everything downstream of denoise)
    second = run(["dvc", "exp", "run", "-S", "study=smoke", "-S", "evaluate.figures=true"], work,
                 env, timeout=1500)
    reran = {s.split("@")[0] for s in stages_run(second)}
    assert reran == {"evaluate", "report"}, f"expected evaluate and report to rerun, got {reran}"
    assert "evaluate.figures" in run(["dvc", "exp", "show", "--no-pager", "--csv"], work, env)
