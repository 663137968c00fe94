"""Fossen's 6-DOF underwater-vehicle model (paper Eq. 5) and its fixed-step RK4 integration.

    eta_dot = J(eta) nu + [V_c; 0]
    M nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(eta) = tau_fins + tau_prop

with ``nu`` the velocity through the water (a constant irrotational current enters the kinematics
only). The hydrodynamic part ``-C_A(nu) nu - D(nu) nu + lift + fins`` is linear in a named set of
coefficients (Prestero 2001's form), ``tau_hydro = Phi(nu, delta) theta`` with the terms in ``TERMS``:
the simulator evaluates exactly this, and the least-squares "mechanistic" baseline of the evaluation
stage can fit ``theta`` with the same ``regressors``.

Arrays are batched: ``nu (..., 6)``, ``eta (..., 6)``, ``delta (..., 2)``, state ``(..., 12)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvid.vehicle.kinematics import eta_dot

if TYPE_CHECKING:
    from auvid.vehicle.params import VehicleParams

U, V, W, P, Q, R = range(6)
DOF_NAMES = ("X", "Y", "Z", "K", "M", "N")

# (name, dof, kind, i, j): kind "prod" -> nu_i nu_j, "abs" -> nu_i |nu_j|,
# "fin" -> u^2 delta_i, "fin2" -> u^2 delta_i^2 (delta index 0 = delta1 rudder, 1 = delta2 planes).
TERMS: tuple[tuple[str, int, str, int, int], ...] = (
    ("Xuu", 0, "abs", U, U), ("Xvr", 0, "prod", V, R), ("Xrr", 0, "prod", R, R),
    ("Xwq", 0, "prod", W, Q), ("Xqq", 0, "prod", Q, Q),
    ("Xuudrdr", 0, "fin2", 0, 0), ("Xuudsds", 0, "fin2", 1, 1),
    ("Yvv", 1, "abs", V, V), ("Yrr", 1, "abs", R, R), ("Yuv", 1, "prod", U, V),
    ("Yur", 1, "prod", U, R), ("Ywp", 1, "prod", W, P), ("Ypq", 1, "prod", P, Q),
    ("Yuudr", 1, "fin", 0, 0),
    ("Zww", 2, "abs", W, W), ("Zqq", 2, "abs", Q, Q), ("Zuw", 2, "prod", U, W),
    ("Zuq", 2, "prod", U, Q), ("Zvp", 2, "prod", V, P), ("Zrp", 2, "prod", R, P),
    ("Zuuds", 2, "fin", 1, 1),
    ("Kpp", 3, "abs", P, P), ("Kvw", 3, "prod", V, W), ("Krw", 3, "prod", R, W),
    ("Kqv", 3, "prod", Q, V), ("Kqr", 3, "prod", Q, R),
    ("Mww", 4, "abs", W, W), ("Mqq", 4, "abs", Q, Q), ("Muw", 4, "prod", U, W),
    ("Muq", 4, "prod", U, Q), ("Mvp", 4, "prod", V, P), ("Mrp", 4, "prod", R, P),
    ("Muuds", 4, "fin", 1, 1),
    ("Nvv", 5, "abs", V, V), ("Nrr", 5, "abs", R, R), ("Nuv", 5, "prod", U, V),
    ("Nur", 5, "prod", U, R), ("Nwp", 5, "prod", W, P), ("Npq", 5, "prod", P, Q),
    ("Nuudr", 5, "fin", 0, 0),
)
TERM_NAMES = tuple(t[0] for t in TERMS)
TERM_DOF = np.array([t[1] for t in TERMS])


def _term_index(kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = [(k, i, j) for k, (_, _, kd, i, j) in enumerate(TERMS) if kd == kind]
    return tuple(np.array(c, dtype=int) for c in zip(*rows, strict=True))


_PROD, _ABS, _FIN, _FIN2 = (_term_index(kind) for kind in ("prod", "abs", "fin", "fin2"))
_ORDER = np.argsort(np.concatenate([_PROD[0], _ABS[0], _FIN[0], _FIN2[0]]))


def regressors(nu, delta) -> np.ndarray:
    """Phi(nu, delta): the (..., K) values of the terms in ``TERMS`` (K = len(TERMS))."""
    nu = np.asarray(nu, dtype=float)
    delta = np.asarray(delta, dtype=float)
    u2 = (nu[..., U] ** 2)[..., None]
    fin = delta[..., _FIN[1]]
    fin2 = delta[..., _FIN2[1]]
    parts = [nu[..., _PROD[1]] * nu[..., _PROD[2]], nu[..., _ABS[1]] * np.abs(nu[..., _ABS[2]]),
             u2 * fin, u2 * fin2 * fin2]
    return np.concatenate(parts, axis=-1)[..., _ORDER]


def coefficient_matrix(theta: dict[str, float]) -> np.ndarray:
    """(6, K) matrix A with tau_hydro = Phi @ A.T; each column holds one coefficient in its DOF row."""
    A = np.zeros((6, len(TERMS)))
    for k, (name, dof, *_rest) in enumerate(TERMS):
        A[dof, k] = theta.get(name, 0.0)
    return A


def coriolis(M: np.ndarray, nu) -> np.ndarray:
    """C(nu) nu for a symmetric inertia matrix M (Fossen 2021, Thm 3.2):

    C(nu) = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]].
    """
    nu = np.asarray(nu, dtype=float)
    nu1, nu2 = nu[..., :3], nu[..., 3:]
    a1 = nu1 @ M[:3, :3].T + nu2 @ M[:3, 3:].T
    a2 = nu1 @ M[3:, :3].T + nu2 @ M[3:, 3:].T
    return np.concatenate([-_cross(a1, nu2), -_cross(a1, nu1) - _cross(a2, nu2)], axis=-1)


def _cross(a, b):
    """a x b over the last axis (np.cross is several times slower on small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _bilinear_parts(M: np.ndarray) -> dict[tuple[int, int, int], float]:
    """Coefficients c[dof, i, j] (i <= j) of the bilinear force -C(nu) nu, by polarisation."""
    eye = np.eye(6)
    f = {i: -coriolis(M, eye[i]) for i in range(6)}
    parts = {}
    for i in range(6):
        for j in range(i, 6):
            value = f[i] if i == j else -coriolis(M, eye[i] + eye[j]) - f[i] - f[j]
            for dof in range(6):
                if abs(value[dof]) > 1e-12:
                    parts[(dof, i, j)] = float(value[dof])
    return parts


def hydrodynamic_coefficients(params: VehicleParams) -> dict[str, float]:
    """theta: -C_A(nu) nu from M_A, cross-flow drag, lift and fin coefficients, by term name.

    The published speed-coupled coefficients (Prestero's Y_uv, Y_ur, ..., N_ur) already contain the
    added-mass (Munk) part, so they replace the C_A part of their term; every other C_A term is
    taken from M_A. A C_A term with no slot in ``TERMS`` (a non-slender M_A) is an error.
    """
    theta = dict.fromkeys(TERM_NAMES, 0.0)
    slots = {(dof, min(i, j), max(i, j)): name for name, dof, kind, i, j in TERMS if kind == "prod"}
    for (dof, i, j), value in _bilinear_parts(params.added_mass_matrix()).items():
        if (dof, i, j) not in slots:
            raise ValueError(f"vehicle {params.name}: added-mass Coriolis term {DOF_NAMES[dof]} "
                             f"nu{i} nu{j} = {value:.3g} has no coefficient slot in TERMS")
        theta[slots[(dof, i, j)]] += value
    for group in (params.quadratic_drag, params.speed_coupled):
        for name, value in group.items():
            if name not in theta:
                raise ValueError(f"vehicle {params.name}: unknown coefficient {name!r}")
            if group is params.speed_coupled:
                theta[name] = float(value)  # published total: added mass + body/fin lift
            else:
                theta[name] += float(value)
    for name, value in params.fins.items():
        if name not in theta:
            raise ValueError(f"vehicle {params.name}: unknown fin coefficient {name!r}")
        theta[name] = float(value)
    return theta


def restoring(eta, weight: float, buoyancy: float, r_g, r_b) -> np.ndarray:
    """g(eta), gravity and buoyancy in the body frame (Fossen 2021, Eq. 4.6)."""
    eta = np.asarray(eta, dtype=float)
    phi, theta = eta[..., 3], eta[..., 4]
    sph, cph, sth, cth = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    Wt, Bt = weight, buoyancy
    xg, yg, zg = r_g
    xb, yb, zb = r_b
    return np.stack([
        (Wt - Bt) * sth,
        -(Wt - Bt) * cth * sph,
        -(Wt - Bt) * cth * cph,
        -(yg * Wt - yb * Bt) * cth * cph + (zg * Wt - zb * Bt) * cth * sph,
        (zg * Wt - zb * Bt) * sth + (xg * Wt - xb * Bt) * cth * cph,
        -(xg * Wt - xb * Bt) * cth * sph - (yg * Wt - yb * Bt) * sth,
    ], axis=-1)


def propeller_force(params: VehicleParams, n_rps, speed) -> tuple[np.ndarray, np.ndarray]:
    """Thrust X (after thrust deduction) and roll torque K from linear K_T(J), K_Q(J) fits.

    Forward: T = rho D^4 (K_T0 |n| n + (K_Tmax - K_T0)/J_max (V_a/D) |n|), V_a = (1 - w) U, and the
    same with K_Q and D^5 for the torque (Python Vehicle Simulator remus100.py); reverse: K_T0 only.
    """
    p = params.propeller
    D = float(p["diameter_m"])
    n = np.asarray(n_rps, dtype=float)
    va = (1.0 - float(p["wake_fraction"])) * np.asarray(speed, dtype=float)
    forward = n > 0
    slope_t = (p["KTmax"] - p["KT0"]) / p["Jmax"] * (va / D) * np.abs(n) * forward
    slope_q = (p["KQmax"] - p["KQ0"]) / p["Jmax"] * (va / D) * np.abs(n) * forward
    thrust = params.rho * D**4 * (p["KT0"] * np.abs(n) * n + slope_t)
    torque = params.rho * D**5 * (p["KQ0"] * np.abs(n) * n + slope_q)
    if not p.get("roll_torque", True):
        torque = np.zeros_like(torque)
    return (1.0 - float(p["thrust_deduction"])) * thrust, torque


def propeller_rps_for_speed(params: VehicleParams, speed: float) -> float:
    """Shaft speed (rps) whose thrust balances the axial drag X_u|u| U^2 in straight, level motion."""
    p = params.propeller
    D = float(p["diameter_m"])
    k = (1.0 - float(p["thrust_deduction"])) * params.rho * D**4
    va = (1.0 - float(p["wake_fraction"])) * speed
    a = k * p["KT0"]
    b = k * (p["KTmax"] - p["KT0"]) / p["Jmax"] * va / D
    drag = -float(params.quadratic_drag["Xuu"]) * speed * abs(speed)
    if a <= 0 or drag <= 0:
        raise ValueError(f"vehicle {params.name}: cannot trim the propeller (K_T0={p['KT0']}, "
                         f"Xuu={params.quadratic_drag['Xuu']})")
    return float((-b + np.sqrt(b * b + 4 * a * drag)) / (2 * a))


class FossenModel:
    """The vehicle's equations of motion: ``derivative(state, delta)`` for a (batch of) 12-state(s).

    ``n_rps`` is the propeller shaft speed (default: trimmed to ``params.cruise_speed_mps``).
    """

    def __init__(self, params: VehicleParams, n_rps: float | None = None, current_ned=None):
        self.params = params
        self.n_rps = propeller_rps_for_speed(params, params.cruise_speed_mps) if n_rps is None \
            else float(n_rps)
        self.current_ned = np.zeros(3) if current_ned is None else np.asarray(current_ned, float)
        self.M_RB = params.rigid_body_mass_matrix()
        self.M_A = params.added_mass_matrix()
        self.M = self.M_RB + self.M_A
        self.M_inv = np.linalg.inv(self.M)
        self.theta = hydrodynamic_coefficients(params)
        self._restoring = (params.weight_N, params.buoyancy, params.r_g_m, params.r_b_m)
        # Fast evaluation of the same force: every bilinear term (the "prod" terms of TERMS and
        # -C_RB(nu) nu) folded into one (36, 6) tensor, the rest as small coefficient blocks.
        A = coefficient_matrix(self.theta)
        self._bilinear = np.zeros((6, 6, 6))  # [i, j, dof]
        for k in _PROD[0]:
            _, dof, _, i, j = TERMS[k]
            self._bilinear[i, j, dof] += A[dof, k]
        for (dof, i, j), value in _bilinear_parts(self.M_RB).items():
            self._bilinear[i, j, dof] += value
        self._bilinear = self._bilinear.reshape(36, 6)
        self._abs = A[:, _ABS[0]].T
        self._fin = A[:, np.concatenate([_FIN[0], _FIN2[0]])].T
        # propeller force is affine in the speed at a fixed shaft speed: X = c0 + c1 U
        x0, k0 = propeller_force(params, self.n_rps, 0.0)
        x1, k1 = propeller_force(params, self.n_rps, 1.0)
        self._thrust = (float(x0), float(x1 - x0))
        self._torque = (float(k0), float(k1 - k0))

    def forces(self, nu, eta, delta) -> np.ndarray:
        """Right-hand side of paper Eq. 5: tau_prop + tau_hydro(nu, delta) - C_RB(nu) nu - g(eta),
        with tau_hydro = Phi(nu, delta) theta = -C_A(nu) nu - D(nu) nu + lift + fins."""
        nu = np.asarray(nu, dtype=float)
        delta = np.asarray(delta, dtype=float)
        pairs = (nu[..., :, None] * nu[..., None, :]).reshape(nu.shape[:-1] + (36,))
        u2 = nu[..., U:U + 1] ** 2
        fins = u2 * np.concatenate([delta[..., _FIN[1]], delta[..., _FIN2[1]] ** 2], axis=-1)
        tau = (pairs @ self._bilinear + (nu[..., _ABS[1]] * np.abs(nu[..., _ABS[2]])) @ self._abs
               + fins @ self._fin)
        speed = np.sqrt(np.sum(nu[..., :3] ** 2, axis=-1))
        tau[..., 0] += self._thrust[0] + self._thrust[1] * speed  # propeller_force, n fixed
        tau[..., 3] += self._torque[0] + self._torque[1] * speed
        return tau - restoring(eta, *self._restoring)

    def forces_reference(self, nu, eta, delta) -> np.ndarray:
        """The same force term by term (regressors, Thm 3.2 C_RB): slow, for tests and reading."""
        tau = regressors(nu, delta) @ coefficient_matrix(self.theta).T
        speed = np.linalg.norm(np.asarray(nu, float)[..., :3], axis=-1)
        thrust, torque = propeller_force(self.params, self.n_rps, speed)
        tau[..., 0] += thrust
        tau[..., 3] += torque
        return tau - coriolis(self.M_RB, nu) - restoring(eta, *self._restoring)

    def nu_dot(self, nu, eta, delta) -> np.ndarray:
        return self.forces(nu, eta, delta) @ self.M_inv.T

    def derivative(self, state, delta) -> np.ndarray:
        """d/dt of the 12-state: [M^-1 (forces); J(eta) nu + V_c].

        Same as ``nu_dot`` + ``kinematics.eta_dot`` (a test checks it), with the sines and cosines
        of the Euler angles computed once for R, T and g: this runs four times per RK4 step.
        """
        x = np.asarray(state, dtype=float)
        u, v, w, p, q, r = (x[..., k] for k in range(6))
        sph, cph = np.sin(x[..., 9]), np.cos(x[..., 9])
        sth, cth = np.sin(x[..., 10]), np.cos(x[..., 10])
        sps, cps = np.sin(x[..., 11]), np.cos(x[..., 11])
        nu = x[..., :6]
        pairs = (nu[..., :, None] * nu[..., None, :]).reshape(nu.shape[:-1] + (36,))
        d = np.asarray(delta, dtype=float)
        u2 = (u * u)[..., None]
        fins = u2 * np.concatenate([d[..., _FIN[1]], d[..., _FIN2[1]] ** 2], axis=-1)
        tau = (pairs @ self._bilinear + (nu[..., _ABS[1]] * np.abs(nu[..., _ABS[2]])) @ self._abs
               + fins @ self._fin)
        speed = np.sqrt(u * u + v * v + w * w)
        W, B, (xg, yg, zg), (xb, yb, zb) = self._restoring
        dwb, gx, gy, gz = W - B, xg * W - xb * B, yg * W - yb * B, zg * W - zb * B
        tau[..., 0] += self._thrust[0] + self._thrust[1] * speed - dwb * sth  # Eq. 4.6 g(eta)
        tau[..., 1] += dwb * cth * sph
        tau[..., 2] += dwb * cth * cph
        tau[..., 3] += self._torque[0] + self._torque[1] * speed + gy * cth * cph - gz * cth * sph
        tau[..., 4] -= gz * sth + gx * cth * cph
        tau[..., 5] += gx * cth * sph + gy * sth
        out = np.empty(x.shape)
        out[..., :6] = tau @ self.M_inv.T
        vc = self.current_ned
        # Fossen 2021, Eq. 2.18 (R) and 2.28-2.29 (T)
        out[..., 6] = (cps * cth * u + (cps * sth * sph - sps * cph) * v
                       + (sps * sph + cps * cph * sth) * w + vc[..., 0])
        out[..., 7] = (sps * cth * u + (cps * cph + sph * sth * sps) * v
                       + (sth * sps * cph - cps * sph) * w + vc[..., 1])
        out[..., 8] = -sth * u + cth * sph * v + cth * cph * w + vc[..., 2]
        out[..., 9] = p + (sph * q + cph * r) * sth / cth
        out[..., 10] = cph * q - sph * r
        out[..., 11] = (sph * q + cph * r) / cth
        return out

    def derivative_reference(self, state, delta) -> np.ndarray:
        """``derivative`` from the readable pieces (forces_reference, kinematics.eta_dot)."""
        state = np.asarray(state, dtype=float)
        nu, eta = state[..., :6], state[..., 6:]
        return np.concatenate([self.forces_reference(nu, eta, delta) @ self.M_inv.T,
                               eta_dot(eta, nu, self.current_ned)], axis=-1)

    def static_heel(self, speed: float) -> float:
        """Roll angle where the propeller torque balances the restoring moment in a straight run."""
        gz = self._restoring[2][2] * self._restoring[0] - self._restoring[3][2] * self._restoring[1]
        torque = self._torque[0] + self._torque[1] * speed
        if gz <= 0:
            return 0.0
        return float(np.arcsin(np.clip(torque / gz, -1.0, 1.0)))

    def rk4_step(self, state, delta, h: float) -> np.ndarray:
        """One classical Runge-Kutta step of length h with the fins held at ``delta``."""
        k1 = self.derivative(state, delta)
        k2 = self.derivative(state + 0.5 * h * k1, delta)
        k3 = self.derivative(state + 0.5 * h * k2, delta)
        k4 = self.derivative(state + h * k3, delta)
        return state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
