"""Free runs of several tests at once: a test whose simulation leaves the envelope stops there
(step and reason recorded), the others go on; rudder saturation is reported per test."""

from __future__ import annotations

import numpy as np
import torch

from auvid.data.schema import STATE
from auvid.evaluation.freerun import free_run
from auvid.models.baselines import DTCNPredictor
from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.ensemble import EnsemblePlant
from auvid.models.features import Envelope, Scaler

INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]
DOFS = list(STATE[:6])
W = 4
V_HIGH = 1.5  # v's envelope: data range [-1, 1] widened by 25 % of the range


def drifting_plant() -> EnsemblePlant:
    """Every DOF held, except sway, which grows by 0.1 m/s a step."""
    models = []
    for d in DOFS:
        m = DTCN(DTCNConfig(len(INPUTS), W, filters=8, neurons=4, keys=2)).eval()
        with torch.no_grad():
            m.head.weight.zero_()
            m.head.bias.fill_(0.1 if d == "v" else 0.0)
        models.append(m)
    scaler = Scaler(np.zeros(len(INPUTS)), np.ones(len(INPUTS)), np.zeros(6), np.ones(6))
    lo = np.array([-1, -1, -1, -1, -1, -1, -0.5, -0.5, -0.35, -0.35])
    env = Envelope.fit(np.stack([lo, -lo])[:, None], INPUTS, 0.25)
    return EnsemblePlant(DTCNPredictor("dtcn", models, DOFS, scaler, "increment"), INPUTS, W,
                         0.04, env, DOFS, "dtcn")


def recorded(v0: float, rows: int, rudder: float = 0.0):
    states = np.zeros((rows, 12))
    states[:, 0], states[:, 1] = 1.0, v0
    rudders = np.zeros((rows, 2))
    rudders[:, 0] = rudder
    return states, rudders


def test_a_run_that_leaves_the_envelope_stops_and_the_others_go_on():
    tests = [recorded(0.5, 40), recorded(-1.0, 12, rudder=0.5), recorded(-1.0, 60)]
    run = free_run(drifting_plant(), [s for s, _ in tests], [r for _, r in tests])
    assert [len(t) for t in run.trajectories] == [40, 12, 60]
    a, b, c = run.trajectories
    # b ends before its sway leaves the envelope: complete
    assert run.stop_step[1] is None and run.stop_reason[1] == "" and np.isfinite(b).all()
    np.testing.assert_allclose(b[W:, 1], -1.0 + 0.1 * np.arange(1, 12 - W + 1), atol=1e-6)
    for i, traj in ((0, a), (2, c)):
        k = run.stop_step[i]
        assert k is not None and "v = " in run.stop_reason[i] and "envelope" in run.stop_reason[i]
        # stopped at the first simulated state outside the envelope: the plant refused to go on
        assert traj[k, 1] > V_HIGH >= traj[k - 1, 1]
        assert np.isfinite(traj[:k + 1]).all() and np.isnan(traj[k + 1:]).all()
    assert run.stop_step[0] < run.stop_step[2]  # each at its own step
    # the first W samples are the data's (the initial window)
    np.testing.assert_array_equal(a[:W], tests[0][0][:W])
    # b's rudder (0.5 rad) beyond the trained 0.35 rad: saturated, reported in degrees
    np.testing.assert_allclose(run.rudder_excess_deg[1], [np.degrees(0.15), 0.0], atol=1e-9)
    assert not run.rudder_excess_deg[0].any() and not run.rudder_excess_deg[2].any()


def test_a_test_that_starts_outside_the_envelope_stops_at_once_and_the_others_run():
    tests = [recorded(0.0, 20), recorded(2.0, 20), recorded(-1.0, 20)]
    run = free_run(drifting_plant(), [s for s, _ in tests], [r for _, r in tests])
    assert run.stop_step[1] == W - 1 and "v = 2" in run.stop_reason[1]
    assert np.isnan(run.trajectories[1][W:]).all()
    assert run.stop_step[2] is None and np.isfinite(run.trajectories[2]).all()
    assert run.stop_step[0] is not None and run.stop_step[0] > W  # it drifted out later
    np.testing.assert_allclose(run.trajectories[2][W:, 1], -1.0 + 0.1 * np.arange(1, 21 - W),
                               atol=1e-6)


class _Spy:
    """Holds every DOF and records the window of features it was given at each step."""

    def __init__(self, dofs):
        self.dofs, self.seen = list(dofs), []

    def predict(self, x, state, rudders):
        self.seen.append(np.array(x[:, -1]))
        return state[:, [STATE.index(d) for d in self.dofs]]


def test_a_model_that_takes_the_propeller_speed_sails_the_logged_one():
    inputs, dofs = ["u", "v", "r", "delta1", "n"], ["u", "v", "r"]
    # trained at 10-12 rps; the test slows the propeller from 12 to 8 rps, below that range
    train = np.array([[0.5, -0.2, -0.1, -0.3, 10.0], [1.5, 0.2, 0.1, 0.3, 12.0]])
    env = Envelope.fit(train[:, None], inputs, 0.25)
    T = 30
    states = np.zeros((T, 12))
    states[:, 0] = 1.0
    n = np.linspace(12.0, 8.0, T)
    for saturate in (False, True):
        spy = _Spy(dofs)
        plant = EnsemblePlant(spy, inputs, W, 0.04, env, dofs, "spy", saturate)
        assert plant.actuators == ("delta1", "delta2", "n")
        actuators = np.column_stack([np.zeros(T), np.zeros(T), n])
        run = free_run(plant, [states], [actuators])
        assert run.stop_step == [None]  # an actuator beyond the range is flagged, not a stop
        given = np.array([s[0, inputs.index("n")] for s in spy.seen])
        # step k is given the logged n of sample k (saturated at 10 rps only when asked)
        expected = n[W - 1:T - 1] if not saturate else np.maximum(n[W - 1:T - 1], 10.0)
        np.testing.assert_allclose(given, expected)
        # the last step is given sample T-2's n: that far below the 10 rps trained
        np.testing.assert_allclose(run.n_excess, [10.0 - n[T - 2]])
        np.testing.assert_allclose(run.rudder_excess_deg[0], [0.0, 0.0])
