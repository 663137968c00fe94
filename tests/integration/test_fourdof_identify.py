"""A 4-DOF (u, v, p, r) vehicle from import to report through `dvc repro`, in a scratch clone.

The CI dataset tests/data/fourdof_logs (horizontal-plane manoeuvres with w, q, z, theta and the
stern plane absent from the logs) is imported with `importer=fourdof_sim` and studied with the
identification-only profile (`study=identify`: simulate, benchmark-samplers, plan and follow
switched off) at tiny budgets.
Every stage takes its DOFs from the manifest (`denoise.channels` and `model.inputs` are `auto`):
Table 6 has free-running rows of u, v, p, r for every method and nothing of w or q.

Wall time (December 2026, this project's 2-core machine while another study ran on it, load
1.5-2.8): 118 s in all, 110 s of CPU; most of it is each stage's start (torch + lightning + mlflow
import in 11 s) and MLflow's first database set-up, not the tiny budgets.
"""

from __future__ import annotations

import math
import re

import pandas as pd
import pytest

from .conftest import run, study_env

pytestmark = pytest.mark.integration

FOUR = {"u", "v", "p", "r"}
TINY = ["study=identify", "importer=fourdof_sim", "importer.figures=false",
        "paths.raw=data/imported", "denoise=smoke", "denoise.levels=[1,2,3]",
        "denoise.figures=false", "tune=smoke",
        "train=smoke", "evaluate=smoke", "train.num_threads=1", "train.registry.register=false",
        "model.window=6", "model.filters=8", "model.neurons=6", "model.keys=3"]


def test_fourdof_import_to_report_through_dvc_repro(scratch_clone):
    work, env = scratch_clone, study_env(scratch_clone)
    out = run(["auvid", "import", "importer=fourdof_sim", "importer.figures=false"], work, env)
    assert "DOFs ['u', 'v', 'p', 'r']" in out
    run(["auvid", "compose", *TINY], work, env)
    log = run(["dvc", "repro"], work, env, timeout=900)
    ran = {s.split("@")[0] for s in re.findall(r"Running stage '([^']+)'", log)}
    assert {"simulate", "benchmark-samplers", "denoise", "tune", "train", "evaluate", "plan",
            "follow", "report"} <= ran, ran

    # the report is written and says why the stages that do not apply did not run
    md = (work / "reports" / "study.md").read_text()
    for stage, group in (("simulate", "simulate"), ("benchmark-samplers", "benchmark"),
                         ("plan", "plan"), ("follow", "follow")):
        assert (f"Stage `{stage}` did not run: switched off in the profile "
                f"(`{group}.enabled: false`)") in md
    assert "imported test logs" in md and "DOFs u v p r" in md

    # Table 6: every method free-running on u, v, p, r, scored or stopped with its reason
    acc = pd.read_csv(work / "reports" / "tables" / "table6_accuracy.csv")
    assert set(acc["dof"]) == FOUR
    free = acc[acc["mode"] == "free-running"]
    methods = {"dtcn", "dbo-dtcn", "arx", "rf", "mechanistic", "hybrid", "sindy", "subnet"}
    assert set(free["method"]) == methods  # persistence: one-step only
    for (method, test), g in free.groupby(["method", "test"]):
        assert set(g["dof"]) == FOUR, (method, test)
        for _, row in g.iterrows():
            scored = math.isfinite(row["r2"])
            stopped = not row["complete"] and isinstance(row["stop_reason"], str) and row["stop_reason"]
            assert scored or stopped, row.to_dict()
    # no invented w / q anywhere: not in the tables, not as a column of the report's Table 6
    assert not {"w", "q"} & set(pd.read_csv(work / "reports/tables/table6_summary.csv")["dof"])
    assert re.search(r"^\| method \| u \| v \| r \| p \|$", md, re.M)
    assert not re.search(r"^\| method \|.*\| (w|q) \|", md, re.M)
    models = (work / "models" / "manifest.json").read_text()
    assert '"w"' not in models and '"q"' not in models
