"""Shared fixtures: the repository, ../shared, and a scratch study folder with its own MLflow store."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("AUVID_SHARED", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"shared data folder {SHARED} not found (set AUVID_SHARED)")
    return SHARED


@pytest.fixture
def study_dir(tmp_path, monkeypatch) -> Path:
    """A scratch study: a copy of conf/, cwd set to it, MLflow in a SQLite file inside it."""
    shutil.copytree(REPO / "conf", tmp_path / "conf")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    monkeypatch.delenv("AUVID_CONF_DIR", raising=False)
    return tmp_path
