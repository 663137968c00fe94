"""Storage helpers of the tuning studies: orphaned RUNNING trials failed with their reason, the
budget count, trial rows, storage URLs."""

from __future__ import annotations

import time

import optuna
import pytest
from optuna.trial import TrialState

from auvid.tuning.hpo import (
    OVER_BUDGET,
    counted,
    fail_orphans_without_heartbeat,
    fail_running,
    open_storage,
    storage_url,
    trial_rows,
)


def test_fail_running_fails_orphans_of_a_journal_study_with_the_reason(tmp_path):
    study = optuna.create_study(storage=open_storage(f"journal:{tmp_path / 'j.log'}"))
    study.tell(study.ask(), 1.0)
    study.ask()  # a trial a killed process left RUNNING
    assert fail_running(study) == 1
    orphan = study.trials[1]
    assert orphan.state == TrialState.FAIL
    assert orphan.user_attrs["failed_reason"] == "orphaned RUNNING trial"
    assert study.trials[0].state == TrialState.COMPLETE and fail_running(study) == 0


def test_orphans_without_a_heartbeat_are_failed_after_the_grace_period(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    study = optuna.create_study(storage=open_storage(url, heartbeat_s=1))
    study.ask()
    assert fail_orphans_without_heartbeat(study, 30.0) == 0  # too recent: maybe alive
    time.sleep(1.2)
    assert fail_orphans_without_heartbeat(study, 1.0) == 1
    (orphan,) = study.trials
    assert orphan.state == TrialState.FAIL
    assert orphan.user_attrs["failed_reason"] == "orphaned before its first heartbeat"


def test_counted_and_trial_rows_leave_over_budget_and_running_trials_out(tmp_path):
    study = optuna.create_study(storage=open_storage(f"sqlite:///{tmp_path / 's.db'}"))
    study.tell(study.ask(), 2.0)
    study.tell(study.ask(), state=TrialState.FAIL)
    study.tell(study.ask(), state=TrialState.PRUNED)
    over = study.ask()
    over.set_user_attr(OVER_BUDGET, True)
    study.tell(over, state=TrialState.PRUNED)
    study.ask()  # RUNNING
    assert counted(study) == 3
    rows = trial_rows(study)
    assert [(r["number"], r["state"], r["value"]) for r in rows] == [
        (0, "COMPLETE", 2.0), (1, "FAIL", None), (2, "PRUNED", None)]
    assert all(r["duration_s"] >= 0 for r in rows)


def test_storage_urls_and_an_unreachable_store_named_without_its_password(tmp_path):
    assert storage_url(None, tmp_path / "studies", "tune") == \
        f"sqlite:///{(tmp_path / 'studies' / 'tune.db').resolve()}"
    assert (tmp_path / "studies").is_dir()
    assert storage_url("journal:x.log", tmp_path, "tune") == "journal:x.log"
    with pytest.raises(ConnectionError, match=r"postgresql://\*\*\*@127.0.0.1:1/x is unreachable"):
        open_storage("postgresql://me:secret@127.0.0.1:1/x")


def test_tuning_samplers_by_name_include_the_debiased_dbo():
    from auvid.tuning.hpo import make_sampler
    from auvid.tuning.sampler import DBOSampler

    paper, debiased = make_sampler("dbo", 3, 40), make_sampler("dbo-centroid", 3, 40)
    assert isinstance(paper, DBOSampler) and isinstance(debiased, DBOSampler)
    assert (paper._centre, paper._reference_bounds) == ("origin", True)
    assert (debiased._centre, debiased._reference_bounds) == ("centroid", False)
    assert paper._n_gen == debiased._n_gen == 9  # 40 trials of 4 beetles: initial + 9 generations
    with pytest.raises(ValueError, match="unknown sampler 'dbo-x'"):
        make_sampler("dbo-x", 3, 40)


def test_the_runner_asks_without_optunas_heartbeat_warning(tmp_path):
    """The runner records heartbeats itself around a round, so Optuna's warning that heartbeats
    belong to ``Study.optimize`` is not shown for its ``ask`` (it is for a bare ``ask``)."""
    import warnings

    from auvid.tuning.runner import StudyHandle, run_rounds

    space = {"x": optuna.distributions.FloatDistribution(-1.0, 1.0)}
    study = optuna.create_study(storage=open_storage(f"sqlite:///{tmp_path / 's.db'}",
                                                     heartbeat_s=1))
    handle = StudyHandle(study, "random", "u", 0, space,
                         lambda seed: optuna.samplers.RandomSampler(seed=seed))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert run_rounds([handle], lambda tasks: [t.params["x"] ** 2 for t in tasks], 3, 2) == 3
        assert not [w for w in caught if "Heartbeat" in str(w.message)]
        study.ask()
    assert [w for w in caught if "Heartbeat" in str(w.message)]
