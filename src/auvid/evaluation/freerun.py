"""One-step-ahead and free-running prediction of recorded tests with any trained method."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvid.data.schema import RUDDERS, STATE, column_array
from auvid.models.features import windows_of_test
from auvid.vehicle.plant import PlantDiverged


def test_arrays(frame, actuators=RUDDERS) -> tuple[np.ndarray, np.ndarray]:
    """(T, 12) states and (T, A) logged ``actuators`` (the rudders; a plant's ``actuators`` when
    its models also take the propeller speed) of one test table."""
    states = np.stack([column_array(frame, c) if c in frame.columns else np.zeros(len(frame))
                       for c in STATE], axis=1)
    return states, np.stack([column_array(frame, c) for c in actuators], axis=1)


def one_step(predictor, frame, inputs, dofs, window) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k+1 rows, predicted (N, D), measured (N, D)) for every window of one test."""
    w = windows_of_test(frame, inputs, dofs, window)
    return w.k + 1, predictor.predict(w.x, w.state, w.rudders), w.nu_next


@dataclass
class FreeRun:
    """Free-running simulations of several tests (one entry per test)."""

    trajectories: list[np.ndarray]  # (T_i, 12); the data before the start, NaN after a stop
    stop_step: list[int | None]  # the step at which the plant refused to go on, or None
    stop_reason: list[str]  # why ("" for a complete run)
    rudder_excess_deg: list[np.ndarray]  # (2,) largest rudder beyond the trained range [deg]
    # largest propeller speed beyond the trained range [rps] (0 where the models do not take n)
    n_excess: list[float] = field(default_factory=list)


def free_run(plant, states_list: list[np.ndarray], rudders_list: list[np.ndarray]) -> FreeRun:
    """Simulate several tests at once from their first ``window`` samples and recorded rudders
    (or all the plant's actuators, ``test_arrays(frame, plant.actuators)``).

    A test whose simulation leaves the plant's envelope (or goes NaN) stops there and drops out;
    the others go on. Tests are padded to the longest with their last actuators. Actuators beyond
    the range the plant was trained on are reported per test (and saturated where the plant does).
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
    stop: list[int | None] = [None] * B
    reason = [""] * B
    excess = [np.zeros(len(RUDDERS)) for _ in range(B)]
    n_excess = [0.0] * B
    alive = list(range(B))  # batch row i of the plant is test alive[i]

    def record_excess():
        ex = getattr(plant, "actuator_excess", getattr(plant, "rudder_excess", None))
        if ex is not None and len(ex) == len(alive):
            for i, b in enumerate(alive):
                excess[b] = np.maximum(excess[b], np.degrees(ex[i][:len(RUDDERS)]))
                if len(ex[i]) > len(RUDDERS):  # the propeller speed, in rps
                    n_excess[b] = max(n_excess[b], float(ex[i][len(RUDDERS)]))

    while alive:  # a test that starts outside the envelope stops there, the others start
        try:
            plant.reset(np.stack([states_list[b][k0] for b in alive]), rud[alive, k0],
                        history=(hist_s[alive], rud[alive, :k0]))
            break
        except PlantDiverged as exc:
            bad = {alive[i] for i in plant.diverged_rows} or set(alive)
            for b in bad:
                stop[b], reason[b] = k0, str(exc)
            alive = [b for b in alive if b not in bad]
    k = k0
    while k < T - 1 and alive:
        try:
            out[alive, k + 1] = plant.step(rud[alive, k])
            k += 1
        except PlantDiverged as exc:
            record_excess()
            bad = set(plant.diverged_rows)
            for i in bad:
                if k < len(states_list[alive[i]]) - 1:
                    stop[alive[i]], reason[alive[i]] = k, str(exc)
            keep = [i for i in range(len(alive)) if i not in bad]
            alive = [alive[i] for i in keep]
            if alive:
                plant.keep(keep)
    record_excess()
    return FreeRun([out[b, :len(s)] for b, s in enumerate(states_list)], stop, reason, excess,
                   n_excess)
