"""``auvid tune [worker|collect]``: tune the per-DOF DTCN hyperparameters (Table 5, Figure 11).

* ``auvid tune`` runs every (sampler, DOF, seed) study of ``tune.samplers`` x ``tune.dofs`` x
  ``train.seeds`` to ``tune.n_trials`` in one process (rounds of stacked trials, see
  ``auvid.tuning.runner``), then collects.
* ``auvid tune worker`` joins the same studies from another process or machine (same config and
  storage); it never fails RUNNING trials and never collects.
* ``auvid tune collect`` writes the tables, the tuned hyperparameters and the figures.

The study matrix itself (open, run, collect) is ``auvid.tuning.matrix``.
"""

from __future__ import annotations

import time

from auvid.config import ConfigError


def run(cfg, *subcommands: str) -> None:
    from auvid import progress, tracking
    from auvid.tracking.names import redact
    from auvid.tuning import matrix

    mode = subcommands[0] if subcommands else "run"
    if mode not in {"run", "worker", "collect"} or len(subcommands) > 1:
        raise ConfigError(f"auvid tune takes one of: (nothing), worker, collect; got {list(subcommands)}")
    start = time.perf_counter()
    job = matrix.tune_job(cfg)
    handles = matrix.open_studies(job)
    done = []
    if mode != "collect":
        ran = matrix.tune_studies(job, handles, log=tracking.TuningLog(cfg),
                                  worker=(mode == "worker"))
        done.append(f"{ran} trials over {len(handles)} studies in "
                    f"{redact(handles[0].info.get('storage', '')) if handles else '-'}")
    if mode == "collect" or (mode == "run" and not (job.tune.only_dof or job.tune.only_sampler)):
        done.append(collect(cfg, job, handles))
    progress.summary("tune" if mode == "run" else f"tune {mode}", "; ".join(done), start)


def collect(cfg, job, handles) -> str:
    """``matrix.collect`` inside the stage's MLflow run, its tables, files and metrics logged."""
    from auvid import tracking
    from auvid.tuning import matrix

    with tracking.stage_run(cfg, "tune-collect", tags={"sampler": job.tune.sampler}) as stage:
        out = matrix.collect(job, handles)
        for name in ("studies", "summary", "ranks"):
            tracking.log_table(out.tables[name], f"sampler_hpo_{name}.csv")
        tracking.log_files(out.files + out.figures)
        tracking.log_metrics(out.metrics)
        tracking.TuningLog(cfg).log_summary(out.tables["curves"], stage.info.run_id)
    return out.summary
