"""Kinematics: rotation matrices orthonormal, T inverse of the angular-velocity map, batching."""

from __future__ import annotations

import numpy as np
import pytest

from auvid.vehicle.kinematics import J, Rzyx, Tzyx, eta_dot, wrap_angle


def test_rotation_matrices_orthonormal_with_unit_determinant():
    rng = np.random.default_rng(1)
    phi, theta, psi = rng.uniform(-np.pi, np.pi, (3, 200))
    theta = theta / 2.2  # stay away from +-90 deg
    R = Rzyx(phi, theta, psi)
    assert R.shape == (200, 3, 3)
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), eye, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_rzyx_composes_elementary_rotations():
    phi, theta, psi = 0.3, -0.4, 2.0
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    Ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    Rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    np.testing.assert_allclose(Rzyx(phi, theta, psi), Rz @ Ry @ Rx, atol=1e-14)


def test_tzyx_inverts_the_body_rate_map():
    # omega_b = T^-1 Theta_dot with T^-1 = [[1,0,-s th],[0,c ph, c th s ph],[0,-s ph, c th c ph]]
    phi, theta = 0.5, 0.7
    c, s = np.cos, np.sin
    Tinv = np.array([[1, 0, -s(theta)], [0, c(phi), c(theta) * s(phi)],
                     [0, -s(phi), c(theta) * c(phi)]])
    np.testing.assert_allclose(Tzyx(phi, theta) @ Tinv, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError, match="90 deg"):
        Tzyx(0.0, np.pi / 2)


def test_eta_dot_batched_matches_single_and_adds_current():
    rng = np.random.default_rng(2)
    eta = rng.normal(size=(5, 6)) * 0.5
    nu = rng.normal(size=(5, 6))
    vc = np.array([0.2, -0.1, 0.0])
    batched = eta_dot(eta, nu, vc)
    for i in range(5):
        single = J(eta[i]) @ nu[i]
        single[:3] += vc
        np.testing.assert_allclose(batched[i], single, atol=1e-12)


def test_heading_east_moves_east():
    d = eta_dot([0, 0, 0, 0, 0, np.pi / 2], [1.5, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(d[:3], [0, 1.5, 0], atol=1e-12)


def test_wrap_angle_range():
    a = wrap_angle(np.array([3 * np.pi, -3 * np.pi + 0.1, 0.2]))
    assert np.all(a >= -np.pi) and np.all(a < np.pi)
    np.testing.assert_allclose(np.cos(a), np.cos([3 * np.pi, -3 * np.pi + 0.1, 0.2]), atol=1e-12)
