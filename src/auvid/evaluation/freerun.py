"""One-step-ahead and free-running prediction of recorded tests with any trained method."""

from __future__ import annotations

import numpy as np

from auvid.data.schema import RUDDERS, STATE, column_array
from auvid.models.features import test_windows
from auvid.vehicle.plant import PlantDiverged


def test_arrays(frame) -> tuple[np.ndarray, np.ndarray]:
    """(T, 12) states and (T, 2) rudders of one test table."""
    states = np.stack([column_array(frame, c) if c in frame.columns else np.zeros(len(frame))
                       for c in STATE], axis=1)
    return states, np.stack([column_array(frame, c) for c in RUDDERS], axis=1)


def one_step(predictor, frame, inputs, dofs, window) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k+1 rows, predicted (N, D), measured (N, D)) for every window of one test."""
    w = test_windows(frame, inputs, dofs, window)
    return w.k + 1, predictor.predict(w.x, w.state, w.rudders), w.nu_next


def free_run(plant, states_list: list[np.ndarray], rudders_list: list[np.ndarray]):
    """Simulate several tests at once from their first ``window`` samples and recorded rudders.

    Returns ``(trajectories, diverged)``: one (T_i, 12) array per test (rows before the start are
    the data; rows after a divergence are NaN) and per test the step at which the plant refused
    to go on (None if it did not). Tests are padded to the longest with their last rudders.
    """
    W = plant.window
    T = max(len(s) for s in states_list)
    B = len(states_list)
    rud = np.stack([np.concatenate([r, np.repeat(r[-1:], T - len(r), axis=0)])
                    for r in rudders_list])
    out = np.full((B, T, 12), np.nan)
    k0 = W - 1
    for b, s in enumerate(states_list):
        out[b, :k0 + 1] = s[:k0 + 1]
    hist_s = np.stack([s[:k0] for s in states_list])
    hist_r = rud[:, :k0]
    try:
        plant.reset(np.stack([s[k0] for s in states_list]), rud[:, k0], history=(hist_s, hist_r))
        for k in range(k0, T - 1):
            out[:, k + 1] = plant.step(rud[:, k])
    except PlantDiverged:
        if B == 1:
            step = k0 + plant.steps
            return [out[0, :len(states_list[0])]], [int(step)]
        trajs, div = [], []
        for s, r in zip(states_list, rudders_list, strict=True):
            t1, d1 = free_run(plant, [s], [r])
            trajs += t1
            div += d1
        return trajs, div
    return [out[b, :len(s)] for b, s in enumerate(states_list)], [None] * B
