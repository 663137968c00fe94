"""``auvid report`` on a scratch study: findings first, self-contained HTML, readable files, MLflow."""

from __future__ import annotations

import os
import re
import shutil

import pandas as pd
import pytest

from auvid.cli import main
from auvid.reporting import claims as cl
from auvid.reporting import study
from auvid.reporting.document import Cell, Document, Link, slug
from auvid.reporting.provenance import Provenance
from auvid.reporting.settings import ReportSettings
from auvid.settings import SettingsError, from_section

SOME_TABLES = ("table6_accuracy", "table7_overshoot", "table8_planning", "following_errors")


@pytest.fixture
def scratch_study(study_dir, repo_root):
    """A study folder with some of the committed tables and one committed figure."""
    tables = study_dir / "reports" / "tables"
    tables.mkdir(parents=True)
    for name in SOME_TABLES:
        shutil.copy(repo_root / "reports" / "tables" / f"{name}.csv", tables)
    figs = study_dir / "reports" / "figures" / "planning"
    figs.mkdir(parents=True)
    shutil.copy(repo_root / "reports" / "figures" / "planning" / "route_chart.png", figs)
    return study_dir


def test_report_opens_with_findings_and_embeds_its_figures(scratch_study):
    old = os.umask(0o022)
    try:
        assert main(["report"]) == 0
    finally:
        os.umask(old)
    out = scratch_study / "reports"
    md = (out / "study.md").read_text()
    headings = re.findall(r"^## (.*)$", md, re.M)
    assert headings[0] == "Findings: the paper's claims, checked"
    # one row per claim; the missing stages are named, not hidden
    summary = pd.read_csv(out / "study_claims.csv")
    assert len(summary) == len(cl.RULES)
    na = summary[summary["verdict"] == cl.NOT_COMPARABLE]
    acc = pd.read_csv(out / "tables" / "table6_accuracy.csv")
    trained = "hybrid" in set(acc["method"])  # the committed tables have it since d94d206
    assert set(na["key"]) == {"threshold", "basis", "samplers", "benchmark"} | (
        set() if trained else {"hybrid"})
    assert set(summary.loc[summary["key"] == "hybrid", "verdict"]) <= (
        {cl.HOLDS, cl.FAILS, cl.NO_MODEL_SIMULATES} if trained else {cl.NOT_COMPARABLE})
    assert "table_denoise_threshold_verdict.csv is missing: stage denoise" in md
    assert "Stage `tune` wrote no `sampler_hpo.csv` (not run in this study, or failed)" in md
    assert set(summary.loc[summary["key"] == "accuracy", "verdict"]) <= {cl.HOLDS, cl.FAILS}
    # a DOF that hardly moves shows a dash and a footnote, not R2 = -25,847
    vzz = pd.read_csv(out / "tables" / "table6_accuracy.csv").query(
        "test == 'vzz_10_10' and dof == 'v' and ~moves")
    assert not vzz.empty and (vzz["r2"] < -100).any()
    assert "hardly moves" in md and "\u2014<sup>a</sup>" in md
    assert not re.search(r"-2\.5\d+e\+04|-25\d\d\d", md)
    # the HTML travels alone: figures and tables inside it, no relative links to files
    html = (out / "study.html").read_text()
    assert html.count("<img src='data:image/png;base64,") == 2  # route chart + following plot
    assert "download='table6_accuracy.csv'" in html and "href='data:text/csv;base64," in html
    assert "src='figures" not in html and "href='tables" not in html
    # readable like any other output (the umask, not mkstemp's 0600)
    for name in ("study.md", "study.html", "study_claims.csv"):
        assert (out / name).stat().st_mode & 0o777 == 0o644, name
    assert (out / "study_figures" / "following_vs_current.png").is_file()
    # the summary is a table artifact of the report run in MLflow
    from mlflow import MlflowClient

    client = MlflowClient(os.environ["MLFLOW_TRACKING_URI"])
    exp = client.get_experiment_by_name("auvid")
    run = client.search_runs([exp.experiment_id], "tags.stage = 'report'")[0]
    logged = {a.path for a in client.list_artifacts(run.info.run_id, "report")}
    assert {"report/claims.json", "report/claims.csv", "report/study.html"} <= logged
    assert run.info.run_id in md


def test_report_folder_from_paths_report_and_switched_off_stages_are_said(scratch_study):
    assert main(["report", "paths.report=elsewhere", "plan.enabled=false"]) == 0
    md = (scratch_study / "elsewhere" / "study.md").read_text()
    assert not (scratch_study / "reports" / "study.md").exists()
    assert "Stage `plan` did not run: switched off in the profile (`plan.enabled: false`)" in md


def test_report_settings_are_typed_and_checked():
    good = {"out_dir": "reports", "mlflow_ui": None, "max_figures": 3}
    assert from_section(ReportSettings, good, "report").max_figures == 3
    with pytest.raises(SettingsError, match="report.max_figure"):
        from_section(ReportSettings, {**good, "max_figure": 3}, "report")
    with pytest.raises(SettingsError, match="report.mlflow_ui='ftp://x': String should match pattern"):
        from_section(ReportSettings, {**good, "mlflow_ui": "ftp://x"}, "report")


def _prov(**kw) -> Provenance:
    base = {"study": "s", "profile": "smoke", "seed": 0, "tracking_uri": "sqlite:///mlflow.db",
            "experiment_id": "3", "report_run_id": "r1",
            "stages": [{"stage": "train", "run_id": "abc", "status": "FINISHED", "wall_s": 1.0}]}
    return Provenance(**(base | kw))


def test_runs_are_linked_only_where_a_server_is_configured(tmp_path):
    assert _prov().run_url("abc") is None
    served = _prov(tracking_uri="http://mlflow.example:5000/")
    assert served.run_url("abc") == "http://mlflow.example:5000/#/experiments/3/runs/abc"
    ui = _prov(mlflow_ui="https://ui.example")
    assert ui.run_url("abc") == "https://ui.example/#/experiments/3/runs/abc"
    inputs = study.Inputs(tmp_path, tmp_path, {}, {})
    md = study.build(inputs, ui, "t")[0].to_markdown(tmp_path)
    assert "https://ui.example/#/experiments/3/runs/abc" in md
    md = study.build(inputs, _prov(), "t")[0].to_markdown(tmp_path)
    assert "mlflow ui --backend-store-uri sqlite:///mlflow.db" in md


def test_data_and_source_state_come_from_the_manifest_and_git():
    imported = _prov(manifest={"vehicle": "tanker", "source": "import", "dofs": ["u", "v", "r"],
                               "tests": [{"name": "zz", "split": "validation"}]},
                     manifest_path="data/imported/manifest.json", commit="abc-dirty")
    assert "imported test logs of the `tanker` vehicle" in imported.data_description()
    assert "REMUS" not in imported.data_details() and "DOFs u v r" in imported.data_details()
    assert imported.source_state() == "the source tree had local changes"
    assert _prov(commit="abc").source_state() == "source tree clean"
    assert "without a manifest" in _prov(manifest_path="x/manifest.json").data_description()


def test_document_cells_marks_and_embedded_links(tmp_path):
    csv = tmp_path / "t.csv"
    csv.write_text("a\n1\n")
    doc = Document("T")
    anchor = doc.heading("Route planning (Tables 8 and 9)")
    doc.table(pd.DataFrame({"m": ["x"], "v": [Cell(0.5, bold=True)], "w": [Cell("\u2014", mark="a")]}),
              caption="cap", notes=[("a", "no meaning")])
    doc.text("see ", Link("the CSV", csv), " and **this**")
    md, html = doc.to_markdown(tmp_path), doc.to_html(tmp_path)
    assert anchor == slug("Route planning (Tables 8 and 9)") == "route-planning-tables-8-and-9"
    assert "| x | **0.5** | \u2014<sup>a</sup> |" in md and "<sup>a</sup> no meaning" in md
    assert "[the CSV](t.csv)" in md
    assert f"id='{anchor}'" in html and "<strong>0.5</strong>" in html
    assert "download='t.csv'" in html and "<strong>this</strong>" in html


def test_tables_with_seeds_show_the_median_over_seeds(tmp_path):
    rows = []
    for seed, r2 in ((0, 0.5), (1, 0.7), (2, 0.9)):
        for method in ("dbo-dtcn", "dtcn"):
            rows.append({"method": method, "mode": "free-running", "test": "hzz_10_10", "dof": "r",
                         "rmse": 0.01, "r2": r2 if method == "dbo-dtcn" else 0.1, "moves": True,
                         "reference": "truth", "stop_step": None, "seed": seed})
    inputs = study.Inputs(tmp_path, tmp_path, {"table6_accuracy": pd.DataFrame(rows)}, {})
    md = study.build(inputs, _prov(), "t")[0].to_markdown(tmp_path)
    assert "Median over 3 seeds." in md
    assert "| dbo-dtcn | **0.7** |" in md  # the median of 0.5, 0.7, 0.9, best of the DOF
    assert "seeds in the tables | 0, 1, 2" in md


def test_overshoot_table_of_one_zigzag_with_every_overshoot_reached(tmp_path):
    """All cells text (no dash of a missing overshoot): the closest model is still made bold."""
    osa = pd.DataFrame([
        {"method": "data (denoised)", "seed": None, "test": "zz", "first_osa_deg": 12.6,
         "first_osa_error_pct": 0.0, "second_osa_deg": 16.0, "second_osa_error_pct": 0.0},
        {"method": "dtcn", "seed": 0, "test": "zz", "first_osa_deg": 4.0,
         "first_osa_error_pct": -68.0, "second_osa_deg": 38.3, "second_osa_error_pct": 139.0},
        {"method": "mechanistic", "seed": None, "test": "zz", "first_osa_deg": 9.8,
         "first_osa_error_pct": -21.9, "second_osa_deg": 18.4, "second_osa_error_pct": 15.2}])
    doc = Document("T")
    study._overshoots(doc, osa)
    md = doc.to_markdown(tmp_path)
    assert "| mechanistic | **9.80 deg (-22 %)** | **18.40 deg (+15 %)** |" in md
    assert "| dtcn | 4.00 deg (-68 %) | 38.30 deg (+139 %) |" in md


def _free_runs(methods: dict[str, list], dofs=("u", "v", "r")) -> pd.DataFrame:
    """Free-running Table 6 rows of one test: per method its seeds (``[None]``: trained once)."""
    rows = []
    for method, seeds in methods.items():
        for seed in seeds:
            for i, dof in enumerate(dofs):
                rmse = {"mechanistic": 0.005, "rf": 0.02 * (i + 1)}.get(method, 0.01 * (i + 1))
                rows.append({"method": method, "seed": seed, "mode": "free-running",
                             "test": "zz", "dof": dof, "rmse": rmse, "r2": 0.5, "moves": True,
                             "reference": "truth", "stop_step": None})
    return pd.DataFrame(rows)


def _section(md: str, caption_start: str) -> str:
    start = md.index(caption_start)
    return md[start:md.index("\n\n*", start + 1)]


def test_methods_trained_once_are_in_every_table_in_display_order(tmp_path):
    seeded = [0, 1, 2]
    table = _free_runs({"rf": seeded, "zeta": [None], "mechanistic": [None], "dbo-dtcn": seeded,
                        "dtcn+mirror": seeded, "sindy": [None], "hybrid": seeded, "dtcn": seeded,
                        "persistence": [None], "truth-ceiling": [None], "alpha": seeded})
    inputs = study.Inputs(tmp_path, tmp_path, {"table6_accuracy": table}, {})
    md = study.build(inputs, _prov(), "t")[0].to_markdown(tmp_path)
    relative = _section(md, "*Free-running RMSE against the truth, relative to DBO-DTCN's")
    names = re.findall(r"^\| (\S+) \|", relative, re.M)[2:]
    assert names == ["dtcn", "dbo-dtcn", "dtcn+mirror", "hybrid", "sindy", "mechanistic", "rf",
                     "persistence", "alpha", "zeta"]  # no truth-ceiling: a reference, not a model
    assert "| mechanistic | **0.25** | \u2014 | 3 of 3 |" in relative  # one run: no range
    assert "| rf | 2 | 2 to 2 | 0 of 3 |" in relative
    r2 = _section(md, "*zz: free-running R2")
    assert re.findall(r"^\| (\S+) \|", r2, re.M)[2:] == names


def test_the_opening_says_the_dofs_and_the_stages_that_ran(tmp_path):
    ship = _prov(manifest={"vehicle": "kvlcc2", "source": "import", "dofs": ["u", "v", "r", "p"],
                           "tests": []})
    table = _free_runs({"dbo-dtcn": [0]}, dofs=("r", "u", "p", "v"))
    inputs = study.Inputs(tmp_path, tmp_path, {"table6_accuracy": table}, {})
    opening = study.build(inputs, ship, "t")[0].to_markdown(tmp_path).split("\n\n")[1]
    assert "identified a 4-DOF motion model (u v r p) from imported test logs" in opening
    assert "6-DOF" not in opening and "planned" not in opening and "followed" not in opening
    assert "route planning and path following were not part of this run" in opening
    # without tables the manifest says the DOFs; planning and following where their tables are
    tables = {"table8_planning": pd.DataFrame({"planner": ["astar"]}),
              "following_errors": pd.DataFrame({"plant": ["learned"]})}
    opening = study._opening(ship, tables)[0]
    assert "a 4-DOF motion model (u v r p)" in opening
    assert "then planned a 3D route and followed it through currents" in opening
    assert "a motion model from" in study._opening(_prov(), {})[0]


def _variance(key: str) -> pd.DataFrame:
    """A tuning_variance.csv of two DOFs, as experiments/tuning_variance.py writes it."""
    rows = []
    for dof, share in (("r", 0.05), ("u", 0.61)):
        rows.append({"dof": dof, "study_key": key, "share_config": share, "share_seed": 1 - share,
                     "interval": f"[0.00, {share + 0.2:.2f}]", "share_config_val": 0.3,
                     "configs": 13, "seeds": 3, "rho_trial": 0.1, "rho_full_trial": 0.2,
                     "rho_e20": 0.4, "rho_full_e20": 1.0, "pick_trial": 0.05, "pick_e20": -0.12})
    return pd.DataFrame(rows)


def test_the_tuning_variance_table_is_shown_only_for_this_studys_tuning(tmp_path):
    hpo = pd.DataFrame({"sampler": ["dbo"] * 2, "dof": ["u", "r"], "seed": [0, 0],
                        "best_value": [0.8, 0.9], "untuned_value": [0.9, 0.9],
                        "study": ["auvid-tune-u-dbo-s0-b712481b", "auvid-tune-r-dbo-s0-b712481b"]})
    caption = "*Do the hyperparameters matter next to the seed?"

    def report(tables):
        return study.build(study.Inputs(tmp_path, tmp_path, tables, {}), _prov(), "t")[0] \
            .to_markdown(tmp_path)

    md = report({"sampler_hpo": hpo, "tuning_variance": _variance("b712481b")})
    start = md.index("\n\n", md.index(caption)) + 2
    table = md[start:md.index("\n\n", start)]
    assert re.findall(r"^\| (\w) \|", table, re.M) == ["u", "r"]  # the paper's DOF order
    assert "| u | 0.61 [0.00, 0.81] | 0.39 | 0.3 | 0.1 | 0.4 | +5.0% | -12.0% |" in table
    assert "13 configurations x 3 seeds per DOF" in md
    stale = report({"sampler_hpo": hpo, "tuning_variance": _variance("0000aaaa")})
    assert caption not in stale
    assert "measured on other tuning studies (key 0000aaaa; this study's: b712481b)" in stale
    assert "experiments/tuning_variance.py" in report({"sampler_hpo": hpo})


def test_a_scheduled_tuning_shows_its_rungs_and_budget_per_sampler(tmp_path):
    hpo = pd.DataFrame({"sampler": ["random", "dbo", "dbo"], "dof": ["u", "u", "r"],
                        "seed": [0, 0, 0], "best_value": [0.8, 0.7, 0.9],
                        "untuned_value": [0.9] * 3, "trials_rung0": [40] * 3,
                        "trials_rung1": [12, 10, 14], "trials_rung2": [5, 4, 6],
                        "budget": [9.5, 8.0, 10.0],
                        "study": [f"auvid-tune-{d}-{s}-s0-k" for s, d in
                                  (("random", "u"), ("dbo", "u"), ("dbo", "r"))]})

    def report(tables):
        return study.build(study.Inputs(tmp_path, tmp_path, tables, {}), _prov(), "t")[0] \
            .to_markdown(tmp_path)

    md = report({"sampler_hpo": hpo})
    assert "Successive halving over 3 rungs" in md
    assert "| dbo | 40 | 12 | 5 | 9 |" in md and "| random | 40 | 12 | 5 | 9.5 |" in md
    assert md.index("| dbo | 40") < md.index("| random | 40")  # the report's sampler order
    unscheduled = hpo.drop(columns=["trials_rung0", "trials_rung1", "trials_rung2", "budget"])
    assert "Successive halving" not in report({"sampler_hpo": unscheduled})
