"""Assemble ``reports/study.md`` / ``study.html`` from the tables, figures and provenance of a run.

Nothing here computes a result: every number comes from a CSV a stage wrote, from the paper's
published tables (``paper.py``), or from provenance records (git, ``dvc.lock``, MLflow).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from auvid.reporting import paper
from auvid.reporting.document import Document


@dataclass
class Section:
    title: str
    table: str  # CSV file name under the tables folder
    what: str  # one sentence on what the table shows
    summarise: Callable[[pd.DataFrame], pd.DataFrame] | None = None
    paper: Callable[[], pd.DataFrame] | None = None
    paper_note: str = ""
    figures: list[str] = field(default_factory=list)  # globs under the figures folder


def _paper_table1() -> pd.DataFrame:
    return pd.DataFrame(paper.TABLE1, columns=paper.TABLE1_COLUMNS)


def _paper_table5() -> pd.DataFrame:
    rows = [{"dof": d, **paper.TABLE5[d]} for d in paper.DOFS_TABLE_ORDER]
    return pd.DataFrame(rows)


def _paper_table6() -> pd.DataFrame:
    rows = []
    for method, metrics in paper.TABLE6.items():
        for metric, values in metrics.items():
            rows.append({"method": method, "metric": metric,
                         **dict(zip(paper.DOFS_TABLE_ORDER, values, strict=True))})
    return pd.DataFrame(rows)


def _paper_table7() -> pd.DataFrame:
    return pd.DataFrame(paper.TABLE7, columns=paper.TABLE7_COLUMNS)


def _paper_table8() -> pd.DataFrame:
    return pd.DataFrame([{"planner": k, **v} for k, v in paper.TABLE8.items()])


def _paper_table9() -> pd.DataFrame:
    return pd.DataFrame(paper.TABLE9, columns=["x", "y", "z"]).rename_axis("waypoint").reset_index()


def summarise_accuracy(frame: pd.DataFrame) -> pd.DataFrame:
    """Table 6 in the paper's shape: per method and mode, each metric averaged over the test set."""
    keys = [c for c in ("reference", "method", "mode") if c in frame.columns]
    if not keys or "dof" not in frame.columns:
        return frame
    metrics = [m for m in ("rmse", "r2", "smape") if m in frame.columns]
    wide = frame.pivot_table(index=keys, columns="dof", values=metrics, aggfunc="mean")
    order = [d for d in paper.DOFS_TABLE_ORDER if d in frame["dof"].unique()]
    wide = wide.reindex(columns=pd.MultiIndex.from_product([metrics, order]))
    wide.columns = [f"{m}_{d}" for m, d in wide.columns]
    return wide.reset_index()


SECTIONS = [
    Section("Denoising: basis and level (Table 1)", "table1_denoise.csv",
            "Wavelet bases x decomposition levels scored the paper's way (denoised vs noisy) and "
            "against the simulated clean truth.",
            paper=_paper_table1, paper_note="MARIN surge velocity of the 20/20 HZZ, full scale.",
            figures=["denoise/*.png"]),
    Section("Tuned hyperparameters (Table 5)", "table5_hyperparameters.csv",
            "Best hyperparameters per DOF found by the configured sampler.",
            paper=_paper_table5, figures=["tuning/*convergence*.png"]),
    Section("Optimisers on the DTCN tuning task", "sampler_hpo.csv",
            "Best validation RMSE per sampler and DOF at equal trial budgets."),
    Section("Optimisers on benchmark functions (Figure 9)", "sampler_benchmark.csv",
            "Final best values over seeds at equal evaluation budgets, with rank tests.",
            figures=["benchmark/*.png"]),
    Section("Identification accuracy (Table 6)", "table6_accuracy.csv",
            "RMSE, R2 and SMAPE on the three validation manoeuvres, averaged over them, one-step-ahead "
            "and free-running.",
            summarise=summarise_accuracy, paper=_paper_table6,
            paper_note="The paper's prediction set, columns u v r p q w.",
            figures=["identification/*.png"]),
    Section("Overshoot angles (Table 7)", "table7_overshoot.csv",
            "Zigzag overshoot angles of the free-running simulations against the data.",
            paper=_paper_table7, paper_note="10/10 VZZ; data: first 2.00 deg, second 3.72 deg."),
    Section("Route planning (Table 8)", "table8_planning.csv",
            "A*, Theta* and Lazy Theta* from the study's start to its goal.",
            paper=_paper_table8, paper_note="Ningbo-Zhoushan chart, grid units of 10 m / 5 m.",
            figures=["planning/*.png"]),
    Section("Waypoints (Table 9)", "table9_waypoints.csv",
            "The Lazy Theta* route handed to path following, in world coordinates.",
            paper=_paper_table9),
    Section("Path following through currents", "following_errors.csv",
            "Cross-track e_y and vertical-track e_z errors per plant and current speed.",
            figures=["following/*.png"]),
    Section("Learned vs physics model under the same controller", "following_model_gap.csv",
            "How far the identified model's trajectory departs from the physics simulator's."),
]


def build(tables_dir: Path, figures_dir: Path, provenance: dict, title: str,
          max_rows: int = 60, max_figures: int = 6) -> Document:
    doc = Document(title)
    doc.text(f"Profile `{provenance.get('profile')}`, commit `{provenance.get('git_commit')}`. "
             "Every number below is read from the run's artifacts; the paper's values are shown "
             "beside ours for context (its vehicle is a 70.2 m hull, ours a simulated REMUS 100).")
    for sec in SECTIONS:
        doc.heading(sec.title)
        path = Path(tables_dir) / sec.table
        if not path.is_file():
            doc.text(f"Not produced in this run (`{path}` is missing).")
        else:
            doc.text(sec.what + f" Source: `{path}`.")
            frame = pd.read_csv(path)
            shown = sec.summarise(frame) if sec.summarise else frame
            if len(shown) > max_rows:
                doc.text(f"First {max_rows} of {len(shown)} rows; the full table is in the CSV.")
                shown = shown.head(max_rows)
            doc.table(shown, caption="This run")
        if sec.paper is not None:
            doc.table(sec.paper(), caption="Mei et al. 2024" + (f" - {sec.paper_note}"
                                                                  if sec.paper_note else ""))
        figures = sorted({f for g in sec.figures for f in Path(figures_dir).glob(g)})
        for fig in figures[:max_figures]:
            doc.image(fig, fig.stem.replace("_", " "))
        if len(figures) > max_figures:
            doc.text(f"{len(figures) - max_figures} more figures under `{figures_dir}`.")
    doc.heading("Provenance")
    doc.table(pd.DataFrame(
        [{"item": k, "value": str(v)} for k, v in provenance.items() if not isinstance(v, list)]))
    stages = provenance.get("stages")
    if stages:
        doc.table(pd.DataFrame(stages), caption="MLflow runs of the stages (latest per stage)")
    doc.text("Reproduce: `make study` (or `dvc repro`); browse runs with "
             "`mlflow ui --backend-store-uri sqlite:///mlflow.db`.")
    return doc


def dvc_lock_hashes(lock: Path = Path("dvc.lock"), wanted: tuple[str, ...] = ()) -> dict[str, str]:
    """Output path -> DVC md5 from ``dvc.lock`` (all outs, or those in ``wanted``)."""
    from auvid.artifacts import dvc_lock_outs

    return {out["path"]: out["md5"] for out in dvc_lock_outs(lock)
            if out.get("md5") and (not wanted or out.get("path") in wanted)}
