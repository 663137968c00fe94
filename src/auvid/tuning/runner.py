"""Many Optuna studies run together in rounds: ask, evaluate the round at once, tell in order.

Each round asks every unfinished study for as many trials as its sampler can use in parallel
(``batch``; a DBO study the free beetles of its current phase), evaluates all of them in one
call (the DTCN objective trains them as stacked networks), then tells the results in trial
order. Every sampler is re-created before each ask with a seed made from the study's seed and
the trial number, so a study's proposals depend on its own history only, not on which process or
thread asked first: one process gives the same trials, run after run. (Workers racing on one
storage keep the budget exact but give up that order.)

A study's budget counts COMPLETE, PRUNED and FAIL trials (``hpo.counted``); a trial a racing
worker created past the budget is marked ``over_budget`` and not counted.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import warnings
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import optuna
from optuna.trial import TrialState

from auvid.tuning.hpo import counted

OVER_BUDGET = "over_budget"  # user attr of a trial a racing worker created past the budget


@dataclass
class StudyHandle:
    """A study and what the runner needs to drive it."""

    study: optuna.Study
    sampler: str  # name (dbo, tpe, ...)
    dof: str
    seed: int  # replicate seed: the sampler's seed and the trial's training seed
    space: dict  # name -> optuna distribution
    new_sampler: Callable[[int], optuna.samplers.BaseSampler]  # seed -> a fresh sampler
    info: dict = field(default_factory=dict)


@dataclass
class Task:
    """One asked trial: its study, the Optuna trial and its proposed hyperparameters."""

    handle: StudyHandle
    trial: optuna.Trial
    params: dict[str, Any]

    @property
    def number(self) -> int:
        return self.trial.number


def trial_seed(seed: int, number: int) -> int:
    return zlib.crc32(f"{seed}:{number}".encode()) % (2**31)


def _capacity(h: StudyHandle, batch: int) -> int:
    sampler = h.study.sampler
    free = getattr(sampler, "free_slots", None)
    return min(batch, free(h.study)) if callable(free) else batch


def ask_round(handles: Sequence[StudyHandle], batch: int, n_trials: int) -> list[Task]:
    """Trials for one round from every study still below ``n_trials``."""
    tasks = []
    for h in handles:
        study = h.study
        trials = study.get_trials(deepcopy=False)
        running = sum(1 for t in trials if t.state == TrialState.RUNNING)
        missing = n_trials - counted(study) - running
        if missing <= 0:
            continue
        study.sampler = h.new_sampler(trial_seed(h.seed, len(trials)))
        for _ in range(min(missing, _capacity(h, batch))):
            study.sampler = h.new_sampler(trial_seed(h.seed, len(study.get_trials(deepcopy=False))))
            trial = _ask(study, h.space)
            if trial.number >= n_trials + _not_counted_before(study, trial.number):
                trial.set_user_attr(OVER_BUDGET, True)
                study.tell(trial, state=TrialState.PRUNED)
                continue
            tasks.append(Task(h, trial, dict(trial.params)))
    return tasks


def _ask(study: optuna.Study, space: dict) -> optuna.Trial:
    """``study.ask`` without Optuna's warning that storage heartbeats are for ``Study.optimize``:
    this runner records them itself while a round is evaluated (``_heartbeats``)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used")
        return study.ask(fixed_distributions=space)


def _not_counted_before(study: optuna.Study, number: int) -> int:
    """Trials numbered below ``number`` that do not count (earlier over-budget trials)."""
    return sum(1 for t in study.get_trials(deepcopy=False)
               if t.number < number and t.user_attrs.get(OVER_BUDGET))


def tell_round(tasks: Sequence[Task], results: Sequence[Any], on_trial=None) -> None:
    """Tell each study its results in trial order: a finite float completes the trial, an
    ``optuna.TrialPruned`` prunes it (Optuna then gives it its last reported value), anything
    else (an exception, NaN) fails it with the reason in ``failed_reason``."""
    order = sorted(range(len(tasks)), key=lambda i: (tasks[i].handle.study.study_name,
                                                      tasks[i].number))
    for i in order:
        task, res = tasks[i], results[i]
        study = task.handle.study
        if isinstance(res, int | float) and math.isfinite(float(res)):
            frozen = study.tell(task.trial, float(res))
        elif isinstance(res, optuna.TrialPruned):
            frozen = study.tell(task.trial, state=TrialState.PRUNED)
        else:
            reason = (f"{type(res).__name__}: {res}" if isinstance(res, BaseException)
                      else f"objective returned {res!r}")
            task.trial.set_user_attr("failed_reason", reason[:500])
            frozen = study.tell(task.trial, state=TrialState.FAIL)
        if on_trial is not None:
            on_trial(task.handle, frozen)


def run_rounds(handles: Sequence[StudyHandle], evaluate: Callable[[list[Task]], list[Any]],
               n_trials: int, batch: int, on_trial=None, on_round=None,
               poll_s: float = 0.5) -> int:
    """Run every study to ``n_trials``; returns how many trials this call told.

    ``evaluate(tasks)`` returns one value (or exception) per task; it must not raise for a single
    bad trial. ``on_trial(handle, frozen_trial)`` after each tell, ``on_round(i, tasks)`` after
    each round. While trials of other processes (workers) are still running and nothing can be
    asked, it polls every ``poll_s`` seconds until every study has its budget."""
    if n_trials < 1:
        raise ValueError(f"n_trials must be >= 1, got {n_trials}")
    told, rnd = 0, 0
    while True:
        tasks = ask_round(handles, batch, n_trials)
        if not tasks:
            waiting = [h for h in handles if counted(h.study) < n_trials]
            if not waiting:
                return told
            # another process holds the trials still missing (or a DBO phase's every beetle):
            # wait for them to finish, failing any whose heartbeat stopped
            time.sleep(poll_s)
            for h in waiting:
                with contextlib.suppress(Exception):
                    optuna.storages.fail_stale_trials(h.study)
            continue
        try:
            with _heartbeats(tasks):
                results = evaluate(tasks)
        except BaseException:
            for t in tasks:  # never leave this process's trials RUNNING
                t.trial.set_user_attr("failed_reason", "the round's evaluation was interrupted")
                t.handle.study.tell(t.trial, state=TrialState.FAIL)
            raise
        if len(results) != len(tasks):
            raise RuntimeError(f"evaluate returned {len(results)} results for {len(tasks)} tasks")
        tell_round(tasks, results, on_trial)
        told += len(tasks)
        if on_round is not None:
            on_round(rnd, tasks)
        rnd += 1


@contextlib.contextmanager
def _heartbeats(tasks: Sequence[Task]) -> Iterator[None]:
    """Record Optuna heartbeats for the round's trials while they are evaluated (RDB storages
    with a heartbeat interval): a killed process's trials then go stale and the next coordinator
    fails them (``optuna.storages.fail_stale_trials``)."""
    from optuna.storages._heartbeat import BaseHeartbeat

    beats = [(t.handle.study._storage, t.trial._trial_id) for t in tasks
             if isinstance(t.handle.study._storage, BaseHeartbeat)
             and t.handle.study._storage.get_heartbeat_interval()]
    if not beats:
        yield
        return
    interval = min(s.get_heartbeat_interval() for s, _ in beats)
    stop = threading.Event()

    def beat() -> None:
        while True:
            for storage, trial_id in beats:
                with contextlib.suppress(Exception):  # a lost beat only delays a failover
                    storage.record_heartbeat(trial_id)
            if stop.wait(interval):
                return

    thread = threading.Thread(target=beat, name="auvid-heartbeat", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
