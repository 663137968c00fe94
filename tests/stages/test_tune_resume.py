"""``auvid tune`` killed (SIGKILL) in the middle of a round, then run again: nothing lost, nothing
repeated, the killed round's orphan failed and counted."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from auvid.config import compose
from auvid.tuning.hpo import counted, open_storage, wait_for

HERE = Path(__file__).parent


@pytest.fixture
def study(tiny_study, shared_mlflow):
    return "study_name=resume"


def test_sigkill_mid_round_then_resume_loses_and_repeats_nothing(study):
    overrides = ["tune.dofs=[u]", "tune.samplers=[dbo]", "tune.n_trials=10", "tune.heartbeat_s=1",
                 "train.seeds=[0]", study]
    # each round sleeps 4 s: the kill lands while the second round (1 ball roller) is running
    # (a shorter round was missed by the polling on a loaded machine: the kill came after it)
    proc = subprocess.Popen([sys.executable, str(HERE / "tune_worker.py"), "4.0", *overrides],
                            env=os.environ | {"PYTHONUNBUFFERED": "1"})
    cfg = compose(overrides)
    db = Path(cfg.paths.studies) / "tune.db"

    def study():
        storage = open_storage(f"sqlite:///{db.resolve()}")
        (summary,) = optuna.get_all_study_summaries(storage)
        return optuna.load_study(study_name=summary.study_name, storage=storage)

    def second_round_running():
        try:
            s = study()
        except Exception:  # the worker is still creating the storage or the study
            return False
        return counted(s) >= 4 and any(x.state == TrialState.RUNNING for x in s.trials)
    try:
        assert wait_for(second_round_running, 180)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    s = study()
    done = {x.number: (x.params, x.value) for x in s.trials if x.state == TrialState.COMPLETE}
    running = [x.number for x in s.trials if x.state == TrialState.RUNNING]
    assert len(done) == 4 and running == [4]  # the killed round's trial is orphaned
    time.sleep(3)  # past the heartbeat grace period: the orphan is stale now
    subprocess.run([sys.executable, str(HERE / "tune_worker.py"), "0.0", *overrides], check=True,
                   timeout=300)
    after = study().trials
    assert counted(study()) == 10 and len(after) == 10
    assert [x.number for x in after] == list(range(10))  # no gap, no duplicate
    assert after[4].state == TrialState.FAIL  # the orphan: failed and counted, not rerun
    assert all(x.state == TrialState.COMPLETE for x in after if x.number != 4)
    for number, (params, value) in done.items():  # finished trials untouched
        assert (after[number].params, after[number].value) == (params, value)
