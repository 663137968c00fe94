"""The closed loop on a toy plant: goal reached, currents, ILOS, batching, divergence, pre-checks."""

from __future__ import annotations

import numpy as np
import pytest
from control_defaults import autopilot, los

from auvid.control.following import (
    KNOT,
    current_vector,
    follow_route,
    measure_glide_angles,
    measure_turning_radius,
    probe_rudder_signs,
    route_feasibility,
)
from auvid.control.study import model_gap

ROUTE = np.array([[0.0, 0.0, 10.0], [120.0, 20.0, 12.0], [150.0, 150.0, 20.0], [300.0, 180.0, 20.0]])


def start_state(route=ROUTE):
    s = np.zeros(12)
    s[6:9] = route[0]
    d = route[1] - route[0]
    s[11] = np.arctan2(d[1], d[0])
    return s


def test_current_direction_conventions():
    c = current_vector(0.5, 135.0, "from")  # from south-east, flowing to north-west
    assert c[0] > 0 and c[1] < 0 and c[2] == 0
    assert np.isclose(np.linalg.norm(c), 0.5 * KNOT)
    np.testing.assert_allclose(current_vector(0.5, 315.0, "towards"), c, atol=1e-12)
    with pytest.raises(ValueError, match="convention"):
        current_vector(0.5, 135.0, "to")


def test_reaches_the_goal_without_current(toy_plant):
    runs = follow_route(toy_plant(), ROUTE, start_state(), np.zeros((1, 3)), los(),
                        autopilot(), time_limit_s=600.0)
    run = runs[0]
    s = run.summary()
    assert run.reached, run.message
    assert np.linalg.norm(run.states[-1, 6:9] - ROUTE[-1]) <= los().acceptance_radius_m
    assert s["rms_e_y_m"] < 3.0 and s["rms_e_z_m"] < 2.0
    # not far slower than sailing the route length at the surge speed
    length = np.linalg.norm(np.diff(ROUTE, axis=0), axis=1).sum()
    assert s["time_to_goal_s"] < 1.3 * length / 1.5
    assert np.all(np.abs(run.rudders) <= autopilot().fins.max_angle_rad + 1e-12)


def test_integral_los_removes_the_steady_offset_of_a_current(toy_plant):
    route = np.array([[0.0, 0.0, 10.0], [600.0, 0.0, 10.0]])
    current = np.array([[0.0, 0.4, 0.0]])  # pure cross current to starboard
    pure = follow_route(toy_plant(), route, start_state(route), current, los(lookahead_m=8.0),
                        autopilot(), 600.0)[0]
    ilos = follow_route(toy_plant(), route, start_state(route), current,
                        los(lookahead_m=8.0, integral=True), autopilot(), 600.0)[0]
    assert pure.reached and ilos.reached
    offset = pure.summary()["steady_e_y_m"]
    # the PID loop tracks the heading closely, so the pure-LOS offset is near the analytic one
    expected = 8.0 * np.tan(np.arcsin(0.4 / 1.5))
    assert offset == pytest.approx(expected, rel=0.15)
    assert abs(ilos.summary()["steady_e_y_m"]) < 0.1 * abs(offset)


def test_batched_and_sequential_runs_agree(toy_plant):
    currents = np.stack([current_vector(v, 135.0) for v in (0.0, 0.3, 0.5)])
    batched_plant = toy_plant(batched=True)
    batched = follow_route(batched_plant, ROUTE, start_state(), currents, los(), autopilot(), 600.0)
    single = follow_route(toy_plant(batched=False), ROUTE, start_state(), currents, los(),
                          autopilot(), 600.0)
    assert batched_plant.calls == max(len(r.t) for r in batched) - 1  # one batch, not three runs
    for a, b in zip(batched, single, strict=True):
        assert a.status == b.status == "reached"
        np.testing.assert_allclose(a.states, b.states, atol=1e-9)
    # the current pushes the vehicle off the path: errors grow with its speed
    rms = [r.summary()["rms_e_y_m"] for r in batched]
    assert rms[0] < rms[2]


def test_divergence_is_flagged_only_for_the_diverging_run(toy_plant):
    currents = np.stack([current_vector(v, 135.0) for v in (0.0, 0.1, 0.5)])
    plant = toy_plant(diverge_above=0.2, diverge_after_s=20.0)
    runs = follow_route(plant, ROUTE, start_state(), currents, los(), autopilot(), 600.0)
    assert [r.status for r in runs] == ["reached", "reached", "diverged"]
    assert "toy plant left its envelope" in runs[2].message
    assert 19.0 <= runs[2].t_end <= 21.0 and np.isfinite(runs[2].states).all()
    # the undisturbed runs are the same as without the diverging member
    alone = follow_route(toy_plant(), ROUTE, start_state(), currents[:2], los(), autopilot(), 600.0)
    np.testing.assert_allclose(runs[1].states, alone[1].states)
    # the batch went on without the diverged row: nothing was sailed twice
    longest = max(len(r.t) for r in runs) - 1
    assert plant.calls == longest + 1  # the refused step is the one extra call
    assert plant.state.shape[0] == 2


def test_a_plant_that_cannot_drop_rows_stops_every_member_still_sailing(plain_toy_plant):
    currents = np.stack([current_vector(v, 135.0) for v in (0.0, 0.5)])
    plant = plain_toy_plant(diverge_above=0.2, diverge_after_s=20.0)
    runs = follow_route(plant, ROUTE, start_state(), currents, los(), autopilot(), 600.0)
    assert [r.status for r in runs] == ["diverged", "diverged"]
    assert "another member of the batch diverged" in runs[0].message
    assert "toy plant left its envelope" in runs[1].message


def test_time_limit_and_missed_goal(toy_plant):
    run = follow_route(toy_plant(), ROUTE, start_state(), np.zeros((1, 3)), los(),
                       autopilot(), time_limit_s=30.0)[0]
    assert run.status == "time-limit" and "from the goal" in run.message
    assert run.t_end == pytest.approx(30.0)
    # a current far stronger than the vehicle sweeps it past the goal
    run = follow_route(toy_plant(), np.array([[0.0, 0, 10], [100.0, 0, 10]]), start_state(),
                       np.array([[0.0, 3.0, 0.0]]), los(), autopilot(), 300.0)[0]
    assert run.status in {"missed", "time-limit"} and not run.reached


def test_probed_signs_and_turning_radius(toy_plant):
    assert probe_rudder_signs(toy_plant(k_r=-0.5, k_q=0.5), start_state()) == (-1.0, 1.0)
    radius = measure_turning_radius(toy_plant(), start_state(), np.deg2rad(20.0), seconds=30.0)
    assert radius == pytest.approx(1.5 / (0.5 * np.deg2rad(20.0)), rel=0.02)
    # a plant following the wrong sign convention is steered the right way once probed
    plant = toy_plant(k_r=-0.5)
    ap = autopilot(heading_sign=probe_rudder_signs(plant, start_state())[0])
    assert follow_route(plant, ROUTE, start_state(), np.zeros((1, 3)), los(), ap, 600.0)[0].reached


def test_route_feasibility_flags_tight_turns_depths_and_steep_legs():
    ok = route_feasibility(ROUTE, turning_radius_m=10.0, depth_limits_m=(1.0, 100.0), max_pitch_deg=30)
    assert ok == []
    hairpin = np.array([[0.0, 0, 10], [100.0, 0, 10], [95.0, 5.0, 10]])
    problems = route_feasibility(hairpin, 10.0, (1.0, 100.0), 30)
    assert len(problems) == 1 and "waypoint 1" in problems[0] and "turning radius" in problems[0]
    deep = ROUTE.copy()
    deep[2, 2] = 150.0
    problems = route_feasibility(deep, 10.0, (1.0, 100.0), 30)
    assert any("waypoint 2 depth 150.0" in p for p in problems)
    assert any("steeper" in p for p in problems)


class GlidePlant:
    """Constant surge, no heave; the pitch settles at k * delta2 + bias (first order, time constant
    tau): a plant with a steady glide angle, as a real vehicle under a held stern plane."""

    batched = False

    def __init__(self, dt=0.1, speed=1.5, k=0.5, bias_deg=0.0, tau=1.0):
        self.dt, self.speed, self.k, self.bias, self.tau = dt, speed, k, np.deg2rad(bias_deg), tau
        self.current_ned = np.zeros(3)

    def reset(self, state, rudders=None):
        self.state = np.asarray(state, dtype=float).reshape(12).copy()
        self.state[0] = self.speed

    def step(self, rudders):
        from auvid.vehicle.kinematics import eta_dot

        s = self.state
        s[4] = (self.k * rudders[1] + self.bias - s[10]) / self.tau  # q = theta_dot (phi = 0)
        s[6:] += self.dt * eta_dot(s[None, 6:], s[None, :6], np.zeros((1, 3)))[0]
        return s.copy()


def test_glide_angles_are_the_steady_flight_path_angles():
    dive, climb = measure_glide_angles(GlidePlant(), start_state(), np.deg2rad(20.0), 1.0)
    assert dive == pytest.approx(10.0, abs=0.2) and climb == pytest.approx(10.0, abs=0.2)
    # a plant whose stern plane acts the other way round is measured the same once the sign is known
    flipped = measure_glide_angles(GlidePlant(k=-0.5), start_state(), np.deg2rad(20.0), -1.0)
    assert flipped == pytest.approx((dive, climb), abs=1e-6)
    # a nose-up bias: shallower dives, steeper climbs
    dive_b, climb_b = measure_glide_angles(GlidePlant(bias_deg=3.0), start_state(), np.deg2rad(20.0), 1.0)
    assert dive_b == pytest.approx(7.0, abs=0.2) and climb_b == pytest.approx(13.0, abs=0.2)


def test_route_feasibility_flags_legs_steeper_than_the_plants_glide():
    route = np.array([[0.0, 0, 10], [100.0, 0, 10], [200.0, 0, 10 + 100 * np.tan(np.deg2rad(10.0))],
                      [300.0, 0, 10]])
    assert route_feasibility(route, None, (1.0, 100.0), 30, glide_deg=(12.0, 12.0)) == []
    problems = route_feasibility(route, None, (1.0, 100.0), 30, glide_deg=(8.0, 12.0))
    assert len(problems) == 1
    assert "leg 1 (1->2) dives at 10.0 deg" in problems[0] and "dive of 8.0 deg" in problems[0]
    problems = route_feasibility(route, None, (1.0, 100.0), 30, glide_deg=(12.0, 9.0))
    assert len(problems) == 1 and "leg 2 (2->3) climbs at 10.0 deg" in problems[0]


def test_model_gap_compares_trajectories(toy_plant):
    route = np.array([[0.0, 0, 10], [100.0, 30, 10]])
    s0 = np.zeros(12)
    s0[6:9] = route[0]
    currents = np.zeros((1, 3))
    same = follow_route(toy_plant(), route, s0, currents, los(), autopilot(), 200.0)
    other = follow_route(toy_plant(k_r=0.2, tau=3.0), route, s0, currents, los(), autopilot(), 200.0)
    gap = model_gap({("learned", "los", 0): same, ("physics", "los", None): same}, [0.0])
    assert gap.loc[0, "max_position_diff_m"] == pytest.approx(0.0, abs=1e-9)
    gap = model_gap({("learned", "los", 0): other, ("physics", "los", None): same}, [0.0])
    assert gap.loc[0, "max_position_diff_m"] > 0.5
    # every learned plant (compare_methods) is compared with the physics plant of its guidance
    gap = model_gap({("learned", "los", 0): same, ("learned-dtcn", "los", 0): other,
                     ("learned", "ilos", 0): same, ("physics", "los", None): same,
                     ("learned", "los", 1): other}, [0.0])
    assert list(gap.plant) == ["learned", "learned-dtcn", "learned"]  # no physics run with ilos: no row
    assert list(gap.seed) == [0, 0, 1]  # each seed of a method is its own row
    assert gap.set_index("plant").loc["learned-dtcn", "max_position_diff_m"] > 0.5
