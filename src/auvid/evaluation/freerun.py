"""One-step-ahead and free-running prediction of recorded tests with any trained method."""

from __future__ import annotations

import numpy as np

from auvid.data.schema import RUDDERS, STATE, column_array
from auvid.models.features import windows_of_test
from auvid.vehicle.plant import PlantDiverged


def test_arrays(frame) -> tuple[np.ndarray, np.ndarray]:
    """(T, 12) states and (T, 2) rudders of one test table."""
    states = np.stack([column_array(frame, c) if c in frame.columns else np.zeros(len(frame))
                       for c in STATE], axis=1)
    return states, np.stack([column_array(frame, c) for c in RUDDERS], axis=1)


def one_step(predictor, frame, inputs, dofs, window) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k+1 rows, predicted (N, D), measured (N, D)) for every window of one test."""
    w = windows_of_test(frame, inputs, dofs, window)
    return w.k + 1, predictor.predict(w.x, w.state, w.rudders), w.nu_next


def free_run(plant, states_list: list[np.ndarray], rudders_list: list[np.ndarray]):
    """Simulate several tests at once from their first ``window`` samples and recorded rudders.

    Returns ``(trajectories, diverged)``: one (T_i, 12) array per test (rows before the start are
    the data; rows after a divergence are NaN) and per test the step at which the plant refused
    to go on (None if it did not). A test that diverges drops out; the others go on. Tests are
    padded to the longest with their last rudders.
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
    diverged: list[int | None] = [None] * B
    alive = list(range(B))  # batch row i of the plant is test alive[i]
    try:
        plant.reset(np.stack([s[k0] for s in states_list]), rud[:, k0],
                    history=(hist_s, rud[:, :k0]))
    except PlantDiverged:
        return [out[b, :len(s)] for b, s in enumerate(states_list)], [k0] * B
    k = k0
    while k < T - 1 and alive:
        try:
            out[alive, k + 1] = plant.step(rud[alive, k])
            k += 1
        except PlantDiverged:
            bad = set(plant.diverged_rows)
            for i in bad:
                if k < len(states_list[alive[i]]) - 1:
                    diverged[alive[i]] = k
            keep = [i for i in range(len(alive)) if i not in bad]
            alive = [alive[i] for i in keep]
            if alive:
                plant.keep(keep)
    return [out[b, :len(s)] for b, s in enumerate(states_list)], diverged
