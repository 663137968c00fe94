"""``auvid report``: write ``reports/study.md`` and ``reports/study.html`` from the run's artifacts."""

from __future__ import annotations

from pathlib import Path

from auvid import tracking
from auvid.artifacts import atomic_write_text, git_commit
from auvid.reporting.study import build, dvc_lock_hashes


def stage_runs(cfg) -> tuple[str | None, list[dict]]:
    """The study's MLflow experiment id and, per stage, its latest top-level run."""
    import mlflow

    exp = mlflow.get_experiment_by_name(str(cfg.study_name))
    if exp is None:
        return None, []
    runs = mlflow.search_runs([exp.experiment_id], output_format="list",
                              order_by=["attributes.start_time DESC"], max_results=5000)
    latest: dict[str, dict] = {}
    for run in runs:
        tags = run.data.tags
        stage = tags.get("stage")
        if not stage or "mlflow.parentRunId" in tags or stage in latest:
            continue
        end = run.info.end_time or run.info.start_time
        latest[stage] = {"stage": stage, "run_id": run.info.run_id,
                         "status": run.info.status,
                         "wall_s": round((end - run.info.start_time) / 1000.0, 1)}
    return exp.experiment_id, sorted(latest.values(), key=lambda r: r["stage"])


def run(cfg, *subcommands: str) -> None:
    out_dir = Path(cfg.report.get("out_dir", "reports"))
    with tracking.stage_run(cfg, "report") as run_:
        experiment_id, stages = stage_runs(cfg)
        provenance = {
            "profile": cfg.study.profile,
            "study": cfg.study_name,
            "git_commit": git_commit(),
            "mlflow_tracking_uri": tracking.tracking_uri(cfg),
            "mlflow_experiment_id": experiment_id,
            "report_run_id": run_.info.run_id,
            **{f"dvc:{k}": v for k, v in dvc_lock_hashes().items()
               if k.startswith(("data/", "models"))},
            "stages": stages,
        }
        doc = build(Path(cfg.paths.tables), Path(cfg.paths.figures), provenance,
                    title=f"auvid study report: {cfg.study_name}")
        md = atomic_write_text(out_dir / "study.md", doc.to_markdown(out_dir))
        html = atomic_write_text(out_dir / "study.html", doc.to_html(out_dir))
        tracking.log_files([md, html], artifact_path="report")
    print(f"[report] wrote {md} and {html}")
