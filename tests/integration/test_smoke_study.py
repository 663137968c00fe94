"""The smoke profile of the whole study through DVC, in a scratch clone of the working tree.

Runs `dvc repro` of every stage, checks the tables, metrics, plots and report, then changes one
denoising parameter with `dvc exp run -S` and checks that exactly denoise and what depends on it
reran (nothing upstream, nothing on the planning branch).
"""

from __future__ import annotations

import json
import re

import pytest

from .conftest import run, study_env

pytestmark = pytest.mark.integration

TABLES = ["table1_denoise.csv", "table5_hyperparameters.csv", "sampler_hpo.csv",
          "sampler_benchmark.csv", "table6_accuracy.csv", "table7_overshoot.csv",
          "table8_planning.csv", "table9_waypoints.csv", "following_errors.csv"]
UPSTREAM_OF_DENOISE = {"simulate", "plan", "benchmark-samplers"}
DOWNSTREAM_OF_DENOISE = {"denoise", "tune-collect", "train", "evaluate", "follow", "report"}


def stages_run(log: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", log))


def test_smoke_study_end_to_end_then_one_parameter_reruns_only_downstream(scratch_clone):
    work, env = scratch_clone, study_env(scratch_clone)
    run(["auvid", "compose", "study=smoke"], work, env)
    first = run(["dvc", "repro"], work, env, timeout=1500)
    ran = stages_run(first)
    assert UPSTREAM_OF_DENOISE | DOWNSTREAM_OF_DENOISE <= {s.split("@")[0] for s in ran} | ran
    assert any(s.startswith("tune@") for s in ran)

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
    second = run(["dvc", "exp", "run", "-S", "study=smoke", "-S", "denoise.alpha=3"], work, env,
                 timeout=1500)
    reran = stages_run(second)
    base = {s.split("@")[0] for s in reran}
    assert DOWNSTREAM_OF_DENOISE <= base, f"expected downstream stages to rerun, got {reran}"
    assert not (UPSTREAM_OF_DENOISE & base), f"upstream stages reran: {reran}"
    assert "denoise.alpha" in run(["dvc", "exp", "show", "--no-pager", "--csv"], work, env)
