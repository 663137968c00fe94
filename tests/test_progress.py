"""Progress lines: plain lines at a bounded rate without a terminal, bars in one, nothing when
quiet; the verbosity from the config, the environment and the command line."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from auvid import progress
from auvid.progress import Progress, ProgressSettings


@pytest.fixture(autouse=True)
def _restore(monkeypatch):
    monkeypatch.delenv(progress.ENV, raising=False)
    yield
    monkeypatch.delenv(progress.ENV, raising=False)
    progress.configure(ProgressSettings())


def _plain(every_pct=5.0, interval_s=30.0, verbosity="normal"):
    progress.configure(ProgressSettings(verbosity, interval_s, every_pct, "never"))


def test_plain_lines_are_bounded_by_percent_steps():
    _plain(every_pct=10)
    out = io.StringIO()
    with Progress("train", "models", 1000, unit="model", stream=out) as bar:
        for _ in range(1000):
            bar.update(1, note="dtcn s0")
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert 10 <= len(lines) <= 11  # one per 10 % (and none more at close)
    assert all(line.startswith("[train] models: ") for line in lines)
    assert lines[-1].startswith("[train] models: 1000/1000 (100%)")
    assert "left ~0s" in lines[-1] and "dtcn s0" in lines[-1]


def test_plain_lines_every_interval_when_percent_moves_slowly(monkeypatch):
    _plain(every_pct=50, interval_s=30)
    clock = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: clock[0])
    out = io.StringIO()
    bar = Progress("tune", "trials", 100, unit="trial", stream=out)
    for _ in range(10):  # 10 trials over 100 s: no 50 % step, a line per 30 s
        clock[0] += 10.0
        bar.update(1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 3
    # lines at 30, 60 and 90 s; the rate so far gives the time left: 9 trials in 90 s, 91 to go
    assert lines[-1] == ("[tune] trials: 9/100 (9%), 6 trial/min, elapsed 1m30s, left ~15m10s")
    bar.close()
    assert len(out.getvalue().splitlines()) == 4  # the last count, once, at close


def test_quiet_writes_nothing_and_summary_always():
    _plain(verbosity="quiet")
    out = io.StringIO()
    with Progress("train", "models", 10, stream=out) as bar:
        bar.update(10)
    assert out.getvalue() == ""


def test_terminal_gets_a_bar(monkeypatch):
    progress.configure(ProgressSettings(terminal="always"))
    out = io.StringIO()
    with Progress("follow", "simulated s", 50, unit="sim s", stream=out) as bar:
        for t in range(50):
            bar.set(t + 1)
    text = out.getvalue()
    assert "\r" in text and "[follow] simulated s" in text and "50/50" in text


def test_verbosity_precedence(monkeypatch):
    s = progress.configure(ProgressSettings(verbosity="verbose"))
    assert s.verbosity == "verbose"
    monkeypatch.setenv(progress.ENV, "quiet")
    assert progress.configure(ProgressSettings(verbosity="verbose")).verbosity == "quiet"
    assert progress.configure(ProgressSettings(), verbosity="verbose").verbosity == "verbose"
    monkeypatch.setenv(progress.ENV, "loud")
    with pytest.raises(ValueError, match="AUVID_VERBOSITY.*'loud'"):
        progress.configure(ProgressSettings())


def test_config_rejects_bad_progress_settings():
    from auvid.config import ConfigError, compose

    with pytest.raises(ConfigError, match="progress.verbosity='chatty'"):
        compose(["progress.verbosity=chatty"])
    with pytest.raises(ConfigError, match="every_pct"):
        compose(["progress.every_pct=0"])


def test_cli_quiet_and_unknown_option():
    from auvid.cli import CliExit, parse

    assert parse(["train", "--quiet"])[5] == "quiet"
    assert parse(["train", "-v", "train.epochs=1"])[5] == "verbose"
    with pytest.raises(CliExit, match="unknown option '--loud'"):
        parse(["train", "--loud"])


def test_stage_without_terminal_prints_plain_bounded_lines(tmp_path):
    """A tiny stage (the smoke benchmark of the samplers, seconds) through the console script
    with its output piped: plain progress lines, at most one per ``every_pct`` step plus the
    interval's, no carriage return, no warning, and one summary line at the end."""
    repo = Path(__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("AUVID_", "MLFLOW_"))}
    env["MLFLOW_TRACKING_URI"] = f"sqlite:///{tmp_path / 'mlflow.db'}"
    env["AUVID_CONF_DIR"] = str(repo / "conf")
    cmd = [str(Path(sys.executable).with_name("auvid")), "benchmark-samplers", "study=smoke",
           "progress.every_pct=20", f"paths.tables={tmp_path}/tables",
           f"paths.figures={tmp_path}/figures", f"paths.metrics={tmp_path}/metrics"]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    err = done.stderr
    assert "\r" not in err and "\r" not in done.stdout
    lines = [ln for ln in err.splitlines() if ln.startswith("[benchmark-samplers] optimiser runs:")]
    assert 1 <= len(lines) <= 100 / 20 + 2, err
    assert re.match(r"\[benchmark-samplers\] optimiser runs: (\d+)/\1 \(100%\)", lines[-1])
    assert all("left ~" in ln and "run/" in ln for ln in lines)
    assert "warning" not in err.lower(), err
    assert done.stdout.strip().splitlines()[-1].startswith("[benchmark-samplers] done in ")
    quiet = subprocess.run(cmd + ["--quiet"], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=600)
    assert quiet.returncode == 0, quiet.stderr
    assert "optimiser runs:" not in quiet.stderr
    assert quiet.stdout.strip().splitlines() == [quiet.stdout.strip().splitlines()[-1]]
    assert quiet.stdout.startswith("[benchmark-samplers] done in ")


def test_extend_plans_more_work_and_the_lines_follow():
    _plain(every_pct=25)
    out = io.StringIO()
    with Progress("follow", "simulated s", 100, unit="sim s", stream=out) as bar:
        for t in range(1, 101):
            bar.set(t)
        bar.extend(200)  # runs sail on past the plan
        for t in range(101, 151):
            bar.set(t)
    lines = out.getvalue().splitlines()
    assert [ln.split(": ", 1)[1].split(" ")[0] for ln in lines] == [
        "25/100", "50/100", "75/100", "100/100", "150/200"]
