"""Rigid-body kinematics in Euler angles (zyx convention), after Fossen (2021), Ch. 2.

Pure numpy. Every function accepts scalars or arrays with any leading batch shape ``(...)``:
angles of shape ``(...)`` give matrices of shape ``(..., 3, 3)``; ``eta``/``nu`` of shape ``(..., 6)``
give ``(..., 6)``.

Frames: NED earth frame {n} (x north, y east, z down), body frame {b} (x forward, y starboard,
z down). ``eta = [x y z phi theta psi]``, ``nu = [u v w p q r]``.
"""

from __future__ import annotations

import numpy as np

# Cosine of pitch below which T(Theta) is singular (theta = +-90 deg); Euler angles fail there.
_GIMBAL_EPS = 1e-9


def Rzyx(phi, theta, psi) -> np.ndarray:
    """Rotation matrix from {b} to {n}: R = Rz(psi) Ry(theta) Rx(phi).  # Fossen 2021, Eq. 2.18"""
    phi, theta, psi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (phi, theta, psi)))
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    R = np.empty(phi.shape + (3, 3))
    R[..., 0, 0] = cpsi * cth
    R[..., 0, 1] = -spsi * cphi + cpsi * sth * sphi
    R[..., 0, 2] = spsi * sphi + cpsi * cphi * sth
    R[..., 1, 0] = spsi * cth
    R[..., 1, 1] = cpsi * cphi + sphi * sth * spsi
    R[..., 1, 2] = -cpsi * sphi + sth * spsi * cphi
    R[..., 2, 0] = -sth
    R[..., 2, 1] = cth * sphi
    R[..., 2, 2] = cth * cphi
    return R


def Tzyx(phi, theta) -> np.ndarray:
    """Euler-angle rate matrix: Theta_dot = T(Theta) omega_b.  # Fossen 2021, Eq. 2.28-2.29

    Singular at theta = +-90 deg; raises ``ValueError`` there.
    """
    phi, theta = np.broadcast_arrays(np.asarray(phi, dtype=float), np.asarray(theta, dtype=float))
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    if np.any(np.abs(cth) < _GIMBAL_EPS):
        raise ValueError("Tzyx: pitch theta = +-90 deg, Euler angle rates are undefined there")
    T = np.zeros(phi.shape + (3, 3))
    T[..., 0, 0] = 1.0
    T[..., 0, 1] = sphi * sth / cth
    T[..., 0, 2] = cphi * sth / cth
    T[..., 1, 1] = cphi
    T[..., 1, 2] = -sphi
    T[..., 2, 1] = sphi / cth
    T[..., 2, 2] = cphi / cth
    return T


def J(eta) -> np.ndarray:
    """6x6 transformation eta_dot = J(eta) nu, block-diag(R, T).  # Fossen 2021, Eq. 2.40"""
    eta = np.asarray(eta, dtype=float)
    phi, theta, psi = eta[..., 3], eta[..., 4], eta[..., 5]
    out = np.zeros(eta.shape[:-1] + (6, 6))
    out[..., :3, :3] = Rzyx(phi, theta, psi)
    out[..., 3:, 3:] = Tzyx(phi, theta)
    return out


def eta_dot(eta, nu, current_ned=None) -> np.ndarray:
    """Earth-frame rates: [p_dot; Theta_dot] = [R nu1 + V_c; T nu2].

    ``nu`` is the velocity relative to the earth minus the current, i.e. the velocity through the
    water; a constant irrotational current ``current_ned`` (m/s, NED) is added to the position rate
    (Fossen 2021, Sec. 6.7: nu = nu_r + nu_c).
    """
    eta = np.asarray(eta, dtype=float)
    nu = np.asarray(nu, dtype=float)
    phi, theta, psi = eta[..., 3], eta[..., 4], eta[..., 5]
    R = Rzyx(phi, theta, psi)
    T = Tzyx(phi, theta)
    pos_dot = np.einsum("...ij,...j->...i", R, nu[..., :3])
    if current_ned is not None:
        pos_dot = pos_dot + np.asarray(current_ned, dtype=float)
    att_dot = np.einsum("...ij,...j->...i", T, nu[..., 3:])
    return np.concatenate([pos_dot, att_dot], axis=-1)


def wrap_angle(angle):
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
