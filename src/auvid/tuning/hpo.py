"""Hyperparameter studies in an Optuna storage: samplers, search space, storage, resume.

No MLflow, no Hydra here. A study's budget counts every trial that reached COMPLETE, PRUNED or
FAIL (``counted``), so running the same study again (after a kill, or from another worker) only
adds the trials still missing (``auvid.tuning.runner``). A RUNNING trial orphaned by a
killed process is failed through Optuna's heartbeat on RDB storages (SQLite, PostgreSQL, ...);
journal storages have no heartbeat, so the main ``auvid tune`` fails the RUNNING trials it finds
when it starts (extra workers never do).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
from optuna.distributions import BaseDistribution, FloatDistribution, IntDistribution
from optuna.trial import TrialState

from auvid.tracking.names import redact as _redact
from auvid.tuning.settings import SAMPLERS  # noqa: F401 (re-exported)

COUNTED = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)
OVER_BUDGET = "over_budget"  # user attr of a trial a racing worker created past the budget
RUNG_VALUES = "rung_values"  # user attr: a scheduled trial's score at each rung it trained at
STOPPED_AT = "stopped_at"  # user attr: the rung after which the schedule stopped it (PRUNED)


def search_space(space: dict) -> dict[str, BaseDistribution]:
    """``{name: SpaceEntry(low, high, log, int)}`` -> Optuna distributions (Sec. 5.1's box)."""
    out = {}
    for name, e in space.items():
        if e.int:
            out[name] = IntDistribution(int(e.low), int(e.high), log=bool(e.log))
        else:
            out[name] = FloatDistribution(float(e.low), float(e.high), log=bool(e.log))
    return out


def make_sampler(name: str, seed: int, n_trials: int, population: int = 4,
                 space: dict[str, BaseDistribution] | None = None) -> optuna.samplers.BaseSampler:
    """The sampler called ``name``, seeded; DBO's schedule spans ``n_trials``. ``dbo`` is the
    paper's DBO; ``dbo-centroid`` its debiased option (update rules centred on the centroid of the
    personal bests, ordered clipping: ``auvid.tuning.dbo.DBO``)."""
    s = optuna.samplers
    if name in ("dbo", "dbo-centroid"):
        from auvid.tuning.dbo import VARIANTS
        from auvid.tuning.sampler import DBOSampler

        return DBOSampler(population_size=population,
                          n_generations=max(1, n_trials // population - 1), seed=seed,
                          search_space=space, **VARIANTS[name])
    makers: dict[str, Callable[[], optuna.samplers.BaseSampler]] = {
        "tpe": lambda: s.TPESampler(seed=seed),
        # a trial a multi-fidelity schedule stopped is told by its last rung's score (Optuna's
        # rule for pruned trials); without one, no trial has intermediate values and it changes nothing
        "cmaes": lambda: s.CmaEsSampler(seed=seed, warn_independent_sampling=False,
                                        consider_pruned_trials=True),
        "random": lambda: s.RandomSampler(seed=seed),
        "gp": lambda: s.GPSampler(seed=seed),
        "qmc": lambda: s.QMCSampler(seed=seed),
    }
    if name not in makers:
        raise ValueError(f"unknown sampler {name!r}; choose from {list(SAMPLERS)}")
    return makers[name]()


def storage_url(storage: str | None, studies_dir: Path, file_stem: str) -> str:
    """``None`` -> one SQLite file per study under ``studies_dir``; else the URL as given."""
    if storage:
        return str(storage)
    studies_dir.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{(studies_dir / f'{file_stem}.db').resolve()}"


def open_storage(url: str, heartbeat_s: float | None = None):
    """An Optuna storage for ``url``: ``journal:<file>`` or any SQLAlchemy URL (with heartbeat)."""
    if url.startswith("journal:"):
        from optuna.storages.journal import JournalFileBackend, JournalStorage

        path = Path(url.removeprefix("journal:"))
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    kwargs: dict[str, Any] = {}
    if url.startswith("sqlite"):
        kwargs["engine_kwargs"] = {"connect_args": {"timeout": 60}}  # workers wait for the lock
    elif url.startswith("postgresql"):
        kwargs["engine_kwargs"] = {"pool_pre_ping": True, "connect_args": {"connect_timeout": 10}}
    if heartbeat_s:
        kwargs |= {"heartbeat_interval": max(1, int(heartbeat_s)),
                   "grace_period": max(2, int(2 * heartbeat_s))}
    for attempt in range(3):
        try:
            return optuna.storages.RDBStorage(url, **kwargs)
        except Exception as exc:  # driver errors vary; name the store
            # two workers creating a fresh database race on its schema: the loser retries once
            # the winner has committed it
            if attempt == 2 or "alembic_version" not in str(exc) and "already exists" not in str(exc):
                raise ConnectionError(f"Optuna storage {_redact(url)} is unreachable: {exc}") from exc
            time.sleep(0.5 + attempt)
    raise AssertionError("unreachable")


def counted(study: optuna.Study) -> int:
    """Trials that count toward the budget (COMPLETE + PRUNED + FAIL, excluding race overshoots)."""
    return sum(1 for t in study.get_trials(deepcopy=False, states=COUNTED)
               if not t.user_attrs.get(OVER_BUDGET))


def fail_running(study: optuna.Study) -> int:
    """Mark every RUNNING trial FAIL (journal storage, no other worker alive); returns how many."""
    n = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        # the reason first: a finished trial can no longer be updated
        study._storage.set_trial_user_attr(t._trial_id, "failed_reason", "orphaned RUNNING trial")
        if study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL):
            n += 1
    return n


def trial_rows(study: optuna.Study) -> list[dict[str, Any]]:
    """Every counted trial: number, state, value, params, duration and, under a multi-fidelity
    schedule, its score per rung reached (``rungs``; empty otherwise), for tables and plots."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        if t.user_attrs.get(OVER_BUDGET) or t.state not in COUNTED:
            continue
        dur = (t.datetime_complete - t.datetime_start).total_seconds() if (
            t.datetime_complete and t.datetime_start) else math.nan
        rows.append({"number": t.number, "state": t.state.name, "value": t.value,
                     "params": dict(t.params), "duration_s": dur,
                     "rungs": list(t.user_attrs.get(RUNG_VALUES, []))})
    return rows


def wait_for(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.2) -> bool:
    """Poll ``predicate`` until true or ``timeout_s`` passes (used by tests and workers)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


def fail_orphans_without_heartbeat(study: optuna.Study, grace_s: float) -> int:
    """Fail RUNNING trials that never recorded a heartbeat and started over ``grace_s`` ago.

    Optuna's heartbeat fails stale trials only once they have a heartbeat; a worker killed
    between creating a trial and its first heartbeat leaves one RUNNING forever. The main
    ``auvid tune`` (never a worker) fails those on start. RDB storages only; returns how many.
    """
    import datetime

    backend = getattr(study._storage, "_backend", study._storage)
    if not isinstance(backend, optuna.storages.RDBStorage):
        return 0
    from optuna.storages._rdb import models

    session = backend.scoped_session()
    try:
        rows = (session.query(models.TrialModel)
                .filter(models.TrialModel.state == TrialState.RUNNING)
                .filter(models.TrialModel.study_id == study._study_id).all())
        now = datetime.datetime.now()
        ids = [r.trial_id for r in rows if not r.heartbeats and r.datetime_start is not None
               and (now - r.datetime_start).total_seconds() > grace_s]
    finally:
        session.close()
    n = 0
    for trial_id in ids:
        study._storage.set_trial_user_attr(trial_id, "failed_reason",
                                           "orphaned before its first heartbeat")
        if study._storage.set_trial_state_values(trial_id, TrialState.FAIL):
            n += 1
    return n
