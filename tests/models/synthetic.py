"""A small manoeuvring dataset from the Fossen model (batched RK4), for the model/evaluation tests.

Self-contained on purpose (the simulate stage has its own tests): zigzags on either rudder and
turning tests, a few seconds each, split like the paper (training tests + 3 validation tests).
The fixtures at the end serve the model, tuning and stage tests (import them into a conftest or
test module: ``from synthetic import tiny_study, tiny_tables``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvid.data.schema import COLUMNS, Manifest, TestInfo, write_dataset

# name, kind, split, rudder_deg, check_deg
TESTS = [
    ("hzz_20_20", "hzz", "train", 20.0, 20.0),
    ("hzz_m10", "hzz", "train", -10.0, -10.0),
    ("vzz_20_10", "vzz", "train", 20.0, 10.0),
    ("vzz_10_5", "vzz", "train", 10.0, 5.0),
    ("turn_m15", "turning", "train", -15.0, None),
    ("turn_15", "turning", "train", 15.0, None),
    ("turn_m20", "turning", "train", -20.0, None),
    ("hzz_10_10", "hzz", "validation", 10.0, 10.0),
    ("vzz_10_10", "vzz", "validation", 10.0, 10.0),
    ("turn_20", "turning", "validation", 20.0, None),
]


def simulate_tests(vehicle_cfg, duration_s: float = 30.0, rate_hz: float = 25.0,
                   tests=TESTS, substeps: int = 2):
    from auvid.vehicle.model import FossenModel
    from auvid.vehicle.params import VehicleParams

    params = VehicleParams.from_section(vehicle_cfg)
    model = FossenModel(params)
    B, n = len(tests), int(duration_s * rate_hz) + 1
    dt = 1.0 / rate_hz
    u0 = params.cruise_speed_mps
    state = np.zeros((B, 12))
    state[:, 0] = u0
    delta = np.zeros((B, 2))
    rate = np.deg2rad(15.0)  # fin rate, rad/s
    amp = np.deg2rad([t[3] for t in tests])
    check = np.deg2rad([t[4] if t[4] is not None else 0.0 for t in tests])
    kind = [t[1] for t in tests]
    cmd = amp.copy()
    last_side = np.zeros(B)
    out = np.zeros((B, n, 14))
    for k in range(n):
        out[:, k, :12], out[:, k, 12:] = state, delta
        for b in range(B):
            if kind[b] in ("hzz", "vzz"):
                # ITTC zigzag: reverse the rudder each time the angle passes the check angle on
                # the side opposite to the previous reversal
                angle = state[b, 11] if kind[b] == "hzz" else state[b, 10]
                side = np.sign(angle)
                if abs(angle) >= abs(check[b]) and side != last_side[b]:
                    cmd[b] = -cmd[b]
                    last_side[b] = side
        target = np.zeros((B, 2))
        for b in range(B):
            target[b, 1 if kind[b] == "vzz" else 0] = cmd[b] if k * dt >= 1.0 else 0.0
        delta = delta + np.clip(target - delta, -rate * dt, rate * dt)
        h = dt / substeps
        for _ in range(substeps):
            state = model.rk4_step(state, delta, h)
    tables, infos = {}, []
    t = np.arange(n) * dt
    for b, (name, kd, split, rud, chk) in enumerate(tests):
        cols = {"t": t}
        for j, c in enumerate(COLUMNS[1:]):
            cols[c] = out[b, :, j]
        tables[name] = pd.DataFrame(cols)
        infos.append(TestInfo(name=name, kind=kd, split=split, rudder_deg=rud, check_deg=chk,
                              duration_s=duration_s, sample_rate_hz=rate_hz, rows=n))
    return Manifest(tests=infos, vehicle=params.name, sample_rate_hz=rate_hz, source="simulate"), \
        tables


def write_synthetic(folder, vehicle_cfg, **kw):
    manifest, tables = simulate_tests(vehicle_cfg, **kw)
    write_dataset(folder, manifest, tables)
    return manifest, tables


TINY = ["study=smoke", "train.epochs=2", "train.num_threads=1", "model.window=6",
        "model.filters=8", "model.neurons=6", "model.keys=3"]


def tiny_cfg(extra=()):
    """The smoke profile with a tiny DTCN (run in a study folder: ``tiny_study``)."""
    from auvid.config import compose

    return compose([*TINY, *extra])


def tiny_settings(extra=()):
    """(ModelSettings, TrainSettings) of ``tiny_cfg(extra)``."""
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.settings import from_section

    cfg = tiny_cfg(extra)
    return (from_section(ModelSettings, cfg.model, "model"),
            from_section(TrainSettings, cfg.train, "train"))


@pytest.fixture(autouse=True, scope="session")
def one_torch_thread():
    import torch

    torch.set_num_threads(1)  # two threads thrash when the cores are shared (see notes)


@pytest.fixture(scope="session")
def tiny_tables(repo_root):
    """(manifest, tables) of 10 short tests (7 train, 3 validation) from the Fossen model."""
    import os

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
    manifest, tables = tiny_tables
    for folder in ("data/denoised", "data/truth"):
        write_dataset(study_dir / folder, manifest, tables)
    return study_dir
