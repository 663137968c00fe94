"""``TuningLog``: the tuning matrix in MLflow, one run per Optuna study shared by the processes
that work on it (trials as metrics with step = trial number, convergence summaries per sampler
and DOF). It writes through ``MlflowClient`` batches rather than the active-run helpers of
:mod:`auvid.tracking.runs`, because many studies are open at once and trials arrive from several
workers. mlflow is imported inside the methods.
"""

from __future__ import annotations

import contextlib
import time
from typing import Any

from auvid.tracking.names import redact
from auvid.tracking.runs import base_tags, setup


class TuningLog:
    """MLflow for the tuning matrix: one parent run per Optuna study (tags ``sampler``, ``dof``,
    ``seed``, ``optuna_study``, ``role=study``), found by its tags so that workers share it.

    Each trial is logged as metrics of its study's run with ``step`` = trial number: ``value``
    (COMPLETE trials), ``best_value`` (the study's best so far) and ``duration_s``; trial
    hyperparameters as ``param.<name>`` metrics, and the caller's ``extra`` metrics (the tuning's
    score at each rung of a multi-fidelity schedule, ``rung<k>.value``). Metrics are buffered and written in batches (a
    nested run per trial would be several store round trips each, for thousands of trials per
    study matrix): every ``FLUSH_EVERY`` metrics of a run, and every ``FLUSH_S`` seconds, so that
    the MLflow UI shows a running tuning as it goes.
    ``log_summary`` adds one run per (sampler, DOF) with the median and range of the best value
    over the seeds per trial: the curves the MLflow compare view plots side by side.
    """

    FLUSH_EVERY = 200
    FLUSH_S = 10.0

    def __init__(self, cfg, stage: str = "tune"):
        from mlflow import MlflowClient

        self._client = MlflowClient(setup(cfg))
        self.experiment_id = self._client.get_experiment_by_name(str(cfg.study_name)).experiment_id
        self._tags = base_tags(cfg, stage)
        self.run_ids: dict[str, str] = {}
        self._best: dict[str, float] = {}
        self._buffer: dict[str, list] = {}
        self._flushed = time.monotonic()

    def _run_for(self, study_name: str, run_name: str, tags: dict[str, Any]) -> str:
        if study_name in self.run_ids:
            return self.run_ids[study_name]
        found = self._client.search_runs(
            [self.experiment_id], f"tags.optuna_study = '{study_name}' and tags.role = 'study'",
            max_results=1)
        if found:
            run_id = found[0].info.run_id
            self._client.update_run(run_id, "RUNNING")
        else:
            run_id = self._client.create_run(
                self.experiment_id, run_name=run_name,
                tags=self._tags | {k: str(v) for k, v in tags.items()} | {
                    "optuna_study": study_name, "role": "study"}).info.run_id
        self.run_ids[study_name] = run_id
        self._buffer[run_id] = []
        return run_id

    def study(self, handle) -> str:
        """The run of ``handle``'s study (created with its params on first sight)."""
        name = handle.study.study_name
        new = name not in self.run_ids
        run_id = self._run_for(name, f"tune-{handle.sampler}-{handle.dof}-s{handle.seed}",
                               {"sampler": handle.sampler, "dof": handle.dof, "seed": handle.seed,
                                "optuna_storage": redact(handle.info.get("storage", ""))})
        if new:
            import math

            from mlflow.entities import Param

            with contextlib.suppress(Exception):  # params already logged by another worker
                self._client.log_batch(run_id, params=[
                    Param("sampler", handle.sampler), Param("dof", handle.dof),
                    Param("seed", str(handle.seed)), Param("optuna_study", name)])
            # best so far of the trials other processes told before (a resumed run, a worker)
            done = [t.value for t in handle.study.get_trials(deepcopy=False)
                    if t.state.name == "COMPLETE" and t.value is not None and math.isfinite(t.value)]
            self._best[run_id] = min(done, default=math.inf)
        return run_id

    def trial(self, handle, frozen, extra: dict[str, float] | None = None) -> None:
        """Log ``frozen`` (an Optuna trial just told) and the ``extra`` metrics of it."""
        import math

        from mlflow.entities import Metric

        run_id = self.study(handle)
        now, n = int(time.time() * 1000), int(frozen.number)
        out = self._buffer[run_id]
        if frozen.value is not None and frozen.state.name == "COMPLETE" and math.isfinite(frozen.value):
            out.append(Metric("value", float(frozen.value), now, n))
            self._best[run_id] = min(self._best.get(run_id, math.inf), float(frozen.value))
        if math.isfinite(self._best.get(run_id, math.inf)):
            out.append(Metric("best_value", self._best[run_id], now, n))
        if frozen.datetime_complete and frozen.datetime_start:
            out.append(Metric("duration_s", (frozen.datetime_complete
                                             - frozen.datetime_start).total_seconds(), now, n))
        for k, v in frozen.params.items():
            out.append(Metric(f"param.{k}", float(v), now, n))
        for k, v in (extra or {}).items():
            if v is not None and math.isfinite(v):
                out.append(Metric(k, float(v), now, n))
        if len(out) >= self.FLUSH_EVERY:
            self._flush(run_id)
        if time.monotonic() - self._flushed >= self.FLUSH_S:
            for rid in list(self._buffer):
                self._flush(rid)
            self._flushed = time.monotonic()

    def _flush(self, run_id: str) -> None:
        metrics = self._buffer.get(run_id) or []
        for i in range(0, len(metrics), 1000):  # MLflow's batch limit
            self._client.log_batch(run_id, metrics=metrics[i:i + 1000])
        self._buffer[run_id] = []

    def finish(self, handles) -> None:
        for h in handles:
            run_id = self.study(h)
            self._flush(run_id)
            self._client.set_terminated(run_id, "FINISHED")

    def log_summary(self, curves, stage_run_id: str | None = None) -> list[str]:
        """One run per (sampler, DOF) (tags ``role=summary``) with ``best_median``,
        ``best_min``, ``best_max`` over the seeds per trial; nested under ``stage_run_id``."""
        from mlflow.entities import Metric

        ids = []
        now = int(time.time() * 1000)
        for (sampler, dof), g in curves.groupby(["sampler", "dof"], sort=False):
            stats = g.groupby("trial")["best_value"].agg(["median", "min", "max"])
            tags = self._tags | {"sampler": sampler, "dof": dof, "role": "summary",
                                 "seeds": str(g["seed"].nunique())}
            if stage_run_id:
                tags["mlflow.parentRunId"] = stage_run_id
            run_id = self._client.create_run(self.experiment_id, run_name=f"tune-{sampler}-{dof}",
                                             tags=tags).info.run_id
            metrics = [Metric(f"best_{k}", float(v), now, int(t))
                       for t, row in stats.iterrows() for k, v in row.items() if v == v]
            for i in range(0, len(metrics), 1000):
                self._client.log_batch(run_id, metrics=metrics[i:i + 1000])
            self._client.set_terminated(run_id, "FINISHED")
            ids.append(run_id)
        return ids
