"""Fixtures of the model tests: one torch thread (the 2 cores are shared), a tiny dataset study."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread():
    import torch

    torch.set_num_threads(1)  # two threads thrash when the cores are shared (see notes)


@pytest.fixture(scope="session")
def tiny_tables(repo_root):
    """(manifest, tables) of 10 short tests (7 train, 3 validation) from the Fossen model."""
    import os

    from synthetic import simulate_tests

    from auvid.config import compose

    cwd = os.getcwd()
    os.chdir(repo_root)
    try:
        cfg = compose([])
    finally:
        os.chdir(cwd)
    return simulate_tests(cfg.vehicle, duration_s=12.0)


@pytest.fixture
def tiny_study(study_dir, tiny_tables):
    """A scratch study whose data/denoised and data/truth hold the tiny dataset."""
    from auvid.data.schema import write_dataset

    manifest, tables = tiny_tables
    for folder in ("data/denoised", "data/truth"):
        write_dataset(study_dir / folder, manifest, tables)
    return study_dir

