"""``auvid report``: ``study.md``, ``study.html`` and the claims table from the run's artifacts."""

from __future__ import annotations

from pathlib import Path

from auvid import tracking
from auvid.artifacts import atomic_write_text, write_csv
from auvid.config import PathSettings
from auvid.settings import from_section

STAGE_GROUPS = ("simulate", "importer", "denoise", "benchmark", "tune", "train", "evaluate", "plan",
                "follow")


def run(cfg, *subcommands: str) -> None:
    from omegaconf import OmegaConf

    from auvid.reporting import claims, figures, study
    from auvid.reporting.provenance import Provenance, switched_off
    from auvid.reporting.settings import ReportSettings

    if subcommands:
        raise ValueError(f"auvid report takes no sub-command, got {list(subcommands)}")
    settings = from_section(ReportSettings, cfg.report, "report")
    paths = from_section(PathSettings, cfg.paths, "paths")
    out_dir = Path(OmegaConf.select(cfg, "paths.report", default=None) or settings.out_dir)
    tables_dir, figures_dir = Path(paths.tables), Path(paths.figures)
    tables = claims.load_tables(tables_dir)
    extra = {}
    if "following_errors" in tables:
        extra["following_vs_current"] = figures.following_vs_current(
            tables["following_errors"], out_dir / "study_figures" / "following_vs_current.png")
    with tracking.stage_run(cfg, "report") as run_:
        experiment_id, stages = tracking.latest_stage_runs(cfg)
        groups = {g: OmegaConf.to_container(cfg[g]) for g in STAGE_GROUPS if g in cfg}
        prov = Provenance.gather(
            data_dir=Path(paths.raw), study=str(cfg.study_name), profile=str(cfg.study.profile),
            seed=OmegaConf.select(cfg, "seed", default=None), tracking_uri=tracking.tracking_uri(cfg),
            mlflow_ui=settings.mlflow_ui, experiment_id=experiment_id,
            report_run_id=run_.info.run_id, stages=stages,
            switched_off=switched_off(groups))
        doc, summary = study.build(study.Inputs(tables_dir, figures_dir, tables, extra), prov,
                                   title=f"auvid study report: {cfg.study_name}",
                                   max_figures=settings.max_figures)
        md = atomic_write_text(out_dir / "study.md", doc.to_markdown(out_dir))
        html = atomic_write_text(out_dir / "study.html", doc.to_html(out_dir))
        table = write_csv(out_dir / "study_claims.csv", summary)
        tracking.log_table(summary, "report/claims.csv")  # and report/claims.json
        tracking.log_files([md, html, table, *extra.values()], artifact_path="report")
    verdicts = summary["verdict"].value_counts().to_dict()
    from auvid.progress import summary as done

    done("report", f"wrote {md}, {html} and {table}: {verdicts}")
