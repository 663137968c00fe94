"""The Fossen 6-DOF physics of a vessel of family ``fossen6dof``: ``VehicleParams``.

``VehicleParams.from_vessel`` takes the checked ``Vessel`` (``auvid.vehicle.vessel``, the one
description of ``conf/vehicle/*.yaml``) and adds the matrices of Fossen's model (paper Eq. 5):
rigid-body mass ``M_RB`` about the body origin, added mass ``M_A``, and the named coefficient set
of the hydrodynamic force (``auvid.vehicle.model.TERMS``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from auvid.settings import settings
from auvid.vehicle.vessel import Vessel


def skew(a) -> np.ndarray:
    """Cross-product matrix S(a) with S(a) b = a x b (Fossen 2021, Eq. 2.10)."""
    a = np.asarray(a, dtype=float)
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@settings(key="vehicle")
class VehicleParams(Vessel):
    """A ``Vessel`` of family ``fossen6dof`` with the simulator's physics; its fields are the
    vessel's. Built with :meth:`from_vessel`; construction (and :meth:`replace`) checks it."""

    def __post_init__(self) -> None:
        if self.family != "fossen6dof":
            raise ValueError(f"vehicle {self.name!r} has family {self.family!r}: the Fossen 6-DOF "
                             "simulator and its baseline need a vehicle with family: fossen6dof "
                             "and its full parameter set (conf/vehicle/remus100.yaml)")
        self.check()
        try:
            np.linalg.cholesky(self.mass_matrix())
        except np.linalg.LinAlgError:
            raise ValueError(f"vehicle {self.name!r}: the mass matrix M_RB + M_A is not positive "
                             "definite (check mass_kg, inertia_kgm2, r_g_m and added_mass)") from None

    # ---- construction -------------------------------------------------------------------------
    @classmethod
    def from_vessel(cls, vessel: Vessel) -> VehicleParams:
        """The physics of ``vessel`` (``from_section(Vessel, cfg.vehicle, "vehicle")``)."""
        return cls(**{f.name: getattr(vessel, f.name) for f in dataclasses.fields(Vessel)})

    @classmethod
    def from_section(cls, section) -> VehicleParams:
        """The physics of a ``vehicle`` config section (``cfg.vehicle`` or a mapping), parsed and
        checked as a ``Vessel``."""
        from auvid.settings import from_section

        return cls.from_vessel(from_section(Vessel, section, "vehicle"))

    @classmethod
    def load(cls, path: str | Path) -> VehicleParams:
        """From a ``conf/vehicle/*.yaml`` file, read as the ``vehicle`` section."""
        import yaml

        return cls.from_section(yaml.safe_load(Path(path).read_text()))

    def replace(self, **changes) -> VehicleParams:
        """A copy with some fields (or nested dict entries, as ``{"fins": {...}}``) changed."""
        merged = {}
        for key, value in changes.items():
            old = getattr(self, key)
            merged[key] = {**old, **value} if isinstance(old, dict) and isinstance(value, dict) else value
        return dataclasses.replace(self, **merged)

    # ---- mass properties ----------------------------------------------------------------------
    @property
    def weight_N(self) -> float:
        return self.mass_kg * self.gravity

    @property
    def buoyancy(self) -> float:
        """Buoyancy force B (N); neutral (B = W) when not configured."""
        return self.weight_N if self.buoyancy_N is None else float(self.buoyancy_N)

    def rigid_body_mass_matrix(self) -> np.ndarray:
        """M_RB about the body origin with the CG at r_g (Fossen 2021, Eq. 3.44)."""
        m = self.mass_kg
        S = skew(self.r_g_m)
        I_o = np.diag([self.inertia_kgm2["Ixx"], self.inertia_kgm2["Iyy"], self.inertia_kgm2["Izz"]])
        M = np.zeros((6, 6))
        M[:3, :3] = m * np.eye(3)
        M[:3, 3:] = -m * S
        M[3:, :3] = m * S
        M[3:, 3:] = I_o
        return M

    def added_mass_matrix(self) -> np.ndarray:
        """M_A = -[hydrodynamic derivatives] (Fossen 2021, Sec. 6.3), symmetric for a slender body."""
        a = self.added_mass
        M = np.zeros((6, 6))
        M[0, 0] = -a["Xudot"]
        M[1, 1], M[1, 5] = -a["Yvdot"], -a["Yrdot"]
        M[2, 2], M[2, 4] = -a["Zwdot"], -a["Zqdot"]
        M[3, 3] = -a["Kpdot"]
        M[4, 2], M[4, 4] = -a["Mwdot"], -a["Mqdot"]
        M[5, 1], M[5, 5] = -a["Nvdot"], -a["Nrdot"]
        return M

    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A (paper Eq. 5)."""
        return self.rigid_body_mass_matrix() + self.added_mass_matrix()

    # ---- actuators ----------------------------------------------------------------------------
    @property
    def rudder_max_rad(self) -> float:
        return float(np.deg2rad(self.actuators["max_deg"]))

    def rudder_rate_rad_s(self, time_scale: float = 1.0) -> float:
        """Fin rate limit: the configured one, or the paper's full-scale rate divided by the time scale
        (model time = time_scale x full-scale time, so rates grow by 1/time_scale)."""
        rate = self.actuators.get("rate_limit_deg_s")
        if rate is None:
            rate = float(self.actuators["full_scale_rate_deg_s"]) / time_scale
        if not float(rate) > 0:
            raise ValueError(f"vehicle.actuators rudder rate must be positive, got {rate}")
        return float(np.deg2rad(rate))

    def coefficients(self) -> dict[str, float]:
        """The named hydrodynamic coefficient set of ``auvid.vehicle.model.TERMS`` (see there)."""
        from auvid.vehicle.model import hydrodynamic_coefficients

        return hydrodynamic_coefficients(self)
