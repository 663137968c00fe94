"""Helpers for tests that run the whole pipeline in a scratch clone of the working tree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

VENV_BIN = Path(sys.executable).parent


def run(cmd: list[str], cwd: Path, env: dict | None = None, timeout: float = 900) -> str:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n"
                             f"{proc.stderr[-4000:]}")
    return proc.stdout + proc.stderr


def study_env(work: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MLFLOW_", "AUVID_CONF"))}
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    env["CI"] = "true"  # quiet progress bars
    env["GIT_AUTHOR_NAME"] = env["GIT_COMMITTER_NAME"] = "auvid-test"
    env["GIT_AUTHOR_EMAIL"] = env["GIT_COMMITTER_EMAIL"] = "test@example.invalid"
    return env


@pytest.fixture
def scratch_clone(tmp_path, repo_root) -> Path:
    """The working tree's tracked and untracked (not ignored) files, committed in a fresh git repo."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=repo_root,
                           capture_output=True, text=True, check=True).stdout.split("\0")
    work = tmp_path / "study"
    for rel in filter(None, files):
        src = repo_root / rel
        if src.is_file():
            dst = work / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    # start from no run at all: the committed dvc.lock describes the default profile's outputs,
    # which a scratch clone does not have
    (work / "dvc.lock").unlink(missing_ok=True)
    env = study_env(work)
    run(["git", "init", "-q", "-b", "main"], work, env)
    run(["git", "add", "-A"], work, env)
    run(["git", "commit", "-qm", "scratch"], work, env)
    return work
