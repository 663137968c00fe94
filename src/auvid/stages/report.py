"""``auvid report``: write ``reports/study.md`` and ``reports/study.html`` from the run's artifacts."""

from __future__ import annotations

from pathlib import Path

from auvid import tracking
from auvid.artifacts import atomic_write_text, git_commit
from auvid.reporting.study import build, dvc_lock_hashes


def run(cfg, *subcommands: str) -> None:
    out_dir = Path(cfg.report.get("out_dir", "reports"))
    with tracking.stage_run(cfg, "report") as run_:
        experiment_id, stages = tracking.latest_stage_runs(cfg)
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
