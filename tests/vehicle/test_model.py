"""Physics of the Fossen model: steady surge, rest, mirrored turns, fins, current, fast == readable."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.vehicle.model import TERMS, FossenModel, hydrodynamic_coefficients, regressors
from auvid.vehicle.plant import Plant
from auvid.vehicle.simulator import PhysicsPlant, constant_law, integrate, trim_state


def test_fast_derivative_equals_the_term_by_term_model(remus):
    params = remus.replace(buoyancy_N=310.0, r_g_m=(0.01, 0.003, 0.02))
    model = FossenModel(params, current_ned=[0.2, -0.1, 0.05])
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 12)) * 0.5
    x[:, 0] = np.abs(x[:, 0]) + 0.5
    d = rng.normal(size=(40, 2)) * 0.2
    np.testing.assert_allclose(model.derivative(x, d), model.derivative_reference(x, d),
                               rtol=1e-10, atol=1e-10)


def test_regressor_form_reproduces_the_force_and_names_every_coefficient(remus):
    theta = remus.coefficients()
    assert set(theta) == {t[0] for t in TERMS}
    # published speed-coupled totals are kept exactly; C_A terms come from the added mass
    assert theta["Yuv"] == remus.speed_coupled["Yuv"]
    assert theta["Xwq"] == pytest.approx(remus.added_mass["Zwdot"])
    assert theta["Mrp"] == pytest.approx(remus.added_mass["Kpdot"] - remus.added_mass["Nrdot"])
    phi = regressors(np.array([1.5, 0.1, 0.0, 0.0, 0.0, 0.2]), np.array([0.1, 0.0]))
    assert phi.shape == (len(TERMS),)
    with pytest.raises(ValueError, match="unknown coefficient"):
        hydrodynamic_coefficients(remus.replace(quadratic_drag={"Xbogus": 1.0}))


def test_steady_surge_at_zero_rudder(remus):
    model = FossenModel(remus)
    x0 = trim_state(model, depth_m=10.0)
    traj = integrate(model, x0, constant_law([0.0, 0.0]), 30.0, 0.04, 0.02, rate=1.0, limit=0.5)
    s = traj.states[0]
    assert s[-1, 0] == pytest.approx(remus.cruise_speed_mps, abs=0.01)
    assert np.ptp(s[:, 0]) < 1e-3  # no speed drift
    assert np.max(np.abs(s[:, [1, 2, 5]])) < 1e-3  # no sway, heave, yaw rate
    assert abs(np.rad2deg(s[-1, 11] - s[0, 11])) < 0.5  # heading held
    assert abs(s[-1, 8] - 10.0) < 0.05  # depth held
    assert s[-1, 6] == pytest.approx(remus.cruise_speed_mps * 30.0, rel=0.01)


def test_at_rest_stays_at_rest_when_neutrally_buoyant(remus):
    model = FossenModel(remus, n_rps=0.0)
    x0 = np.zeros(12)
    x0[8] = 5.0
    traj = integrate(model, x0, constant_law([0.0, 0.0]), 10.0, 0.04, 0.02, rate=1.0, limit=0.5)
    np.testing.assert_allclose(traj.states[0, -1], x0, atol=1e-12)
    # the same vehicle 5 N positively buoyant rises: the check above can fail
    light = FossenModel(remus.replace(buoyancy_N=remus.weight_N + 5.0), n_rps=0.0)
    traj = integrate(light, x0, constant_law([0.0, 0.0]), 10.0, 0.04, 0.02, rate=1.0, limit=0.5)
    assert traj.states[0, -1, 8] < 5.0 - 0.5


def test_mirrored_turns_for_plus_and_minus_rudder(remus):
    params = remus.replace(propeller={"roll_torque": False})  # the propeller torque breaks symmetry
    model = FossenModel(params)
    x0 = np.tile(trim_state(model, depth_m=10.0), (2, 1))
    delta = np.deg2rad([[15.0, 0.0], [-15.0, 0.0]])
    traj = integrate(model, x0, lambda t, x, f: delta, 20.0, 0.04, 0.02, rate=1.9, limit=0.52)
    plus, minus = traj.states
    mirror = np.array([1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1])  # u -v w -p q -r x -y z -phi th -psi
    np.testing.assert_allclose(plus, minus * mirror, atol=1e-9)
    assert abs(np.rad2deg(plus[-1, 11])) > 90  # it did turn


def test_positive_rudder_turns_to_port_and_steady_turn_loses_speed(remus):
    model = FossenModel(remus)
    x0 = trim_state(model, depth_m=10.0)
    traj = integrate(model, x0, constant_law([np.deg2rad(20.0), 0.0]), 30.0, 0.04, 0.02,
                     rate=1.9, limit=0.52)
    s = traj.states[0]
    assert s[-1, 5] < 0  # N_uudr < 0: positive delta1 gives a negative yaw rate
    assert s[-1, 0] < 0.95 * remus.cruise_speed_mps


def test_plant_saturates_and_rate_limits_the_fins(remus):
    plant = PhysicsPlant(remus, dt=0.04, max_step=0.02, time_scale=0.065, settle_s=30.0)
    assert isinstance(plant, Plant)
    plant.reset(plant.trim_state(10.0))
    plant.step(np.deg2rad([40.0, -40.0]))
    rate = remus.rudder_rate_rad_s(0.065)
    np.testing.assert_allclose(plant.fins, [rate * 0.04, -rate * 0.04], rtol=1e-12)
    for _ in range(20):
        plant.step(np.deg2rad([40.0, -40.0]))
    np.testing.assert_allclose(np.rad2deg(plant.fins), [30.0, -30.0])  # max_deg


def test_batched_plant_matches_single_runs_and_current_only_drifts(remus):
    plant = PhysicsPlant(remus, dt=0.04, max_step=0.02, time_scale=0.065, settle_s=30.0)
    x0 = plant.trim_state(10.0)
    currents = np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.0]])
    plant.current_ned = currents
    plant.reset(np.tile(x0, (2, 1)))
    for _ in range(100):
        batch = plant.step(np.deg2rad([[10.0, 0.0], [10.0, 0.0]]))
    single = PhysicsPlant(remus, dt=0.04, max_step=0.02, time_scale=0.065, settle_s=30.0, current_ned=currents[1])
    single.reset(x0)
    for _ in range(100):
        last = single.step(np.deg2rad([10.0, 0.0]))
    np.testing.assert_allclose(batch[1], last, atol=1e-10)
    # a constant current moves the vehicle with the water: same motion, offset V_c t
    np.testing.assert_allclose(batch[1, 6:9] - batch[0, 6:9], currents[1] * 4.0, atol=1e-9)
    np.testing.assert_allclose(batch[1, :6], batch[0, :6], atol=1e-12)


def test_bad_parameters_are_rejected(remus):
    with pytest.raises(ValueError, match=r"^vehicle.mass_kg=-1.0: Input should be greater than 0$"):
        remus.replace(mass_kg=-1.0)
    with pytest.raises(ValueError, match=r"^vehicle: family fossen6dof needs fins$"):
        remus.replace(fins=None)
    with pytest.raises(ValueError, match=r"vehicle 'remus100': the mass matrix M_RB \+ M_A is not "
                                         r"positive definite \(check mass_kg, .*added_mass\)"):
        remus.replace(added_mass={"Xudot": 40.0})


def test_plant_from_settings_uses_the_study_settings(remus, campaign):
    plant = PhysicsPlant.from_settings(remus, campaign, max_step_s=0.01)
    assert plant.dt == pytest.approx(0.04) and plant.n_sub == 4
    assert PhysicsPlant.from_settings(remus, campaign).n_sub == 2  # simulate.max_step_s 0.02
    assert np.rad2deg(plant.rate) == pytest.approx(7.11 / 0.06498, rel=1e-3)  # body-length scaling
