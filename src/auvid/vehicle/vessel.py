"""The vessel description (``conf/vehicle/*.yaml``) as typed settings: ``Vessel``.

A vessel names the model family its physics-based pieces use:

* ``fossen6dof`` - Fossen's 6-DOF equations with the full parameter set (mass properties, added
  mass, damping, fins, propeller): the simulator and the least-squares Fossen baseline
  (``auvid.models.baselines.fit_mechanistic``), which take the vessel's physics,
  ``auvid.vehicle.params.VehicleParams.from_vessel(vessel)``. The REMUS 100 is described this way.
* ``maneuvering`` - a surface ship's standard manoeuvring model (Abkowitz-style polynomials in
  the prime system, ``auvid.models.maneuvering``) on the DOFs the logs have (3-DOF surge-sway-yaw
  or 4-DOF with roll), fitted by least squares in acceleration form. That fit needs no mass,
  inertia or added mass (they are absorbed into the fitted coefficients), so a ship whose mass
  properties are unknown gives them as null; it needs the length (the prime system's scale).

Light module: numpy-free, no torch/mlflow/optuna. Build with
``from_section(Vessel, cfg.vehicle, "vehicle")``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from auvid.settings import Count, Float, NonNegativeFloat, PositiveFloat, settings

# keys only the Fossen 6-DOF description has / needs
FOSSEN_KEYS = ("diameter_m", "r_b_m", "added_mass", "quadratic_drag", "speed_coupled", "fins",
               "propeller")
MANEUVERING_KEYS = ("beam_m", "draft_m", "maneuvering")
MANEUVERING_DOFS = ("u", "v", "w", "p", "q", "r")  # a ship has u, v, (p,) r
INERTIA = ("Ixx", "Iyy", "Izz")  # the moments of inertia a mass description gives


@settings
class ManeuveringSettings:
    """The surface ship's manoeuvring model (``auvid.models.maneuvering``).

    ``terms`` lists, per DOF, the regressors of its non-dimensional acceleration: products of the
    prime-system variables u' = u/U, v' = v/U, r' = rL/U, p' = pL/U, phi, delta (rudder, rad),
    n' = nL/U (propeller) and gl = gL/U^2 (for restoring terms), e.g. ``"v*r*r"``,
    ``"abs(v)*v"``, ``"u*u*delta"``, ``"1"``; DOFs the data lack are dropped, and a term that
    needs an absent variable is an error naming it.
    """

    terms: dict[Literal[MANEUVERING_DOFS], Annotated[tuple[str, ...], Field(min_length=1)]]
    ridge: NonNegativeFloat  # relative ridge penalty of the least squares (0: plain least squares)
    derivative_halfwidth: Count  # acceleration target: central difference over +-h samples
    min_speed_mps: PositiveFloat  # U below this is refused (the prime system divides by U)


@settings(key="vehicle")
class Vessel:
    """``conf/vehicle/<name>.yaml``. Keys of the other family are absent from a file (None here);
    ``check`` says which keys a family needs. Mass properties may be null (unknown) for the
    ``maneuvering`` family only; given ones must be positive."""

    name: str
    family: Literal["fossen6dof", "maneuvering"]
    length_m: PositiveFloat
    rho: PositiveFloat
    gravity: PositiveFloat
    mass_kg: PositiveFloat | None
    inertia_kgm2: dict[str, PositiveFloat | None] | None
    r_g_m: tuple[Float, Float, Float] | None
    cruise_speed_mps: PositiveFloat
    actuators: dict[str, Any]
    # fossen6dof
    diameter_m: PositiveFloat | None = None
    buoyancy_N: Float | None = None
    r_b_m: tuple[Float, Float, Float] | None = None
    added_mass: dict[str, Float] | None = None
    quadratic_drag: dict[str, Float] | None = None
    speed_coupled: dict[str, Float] | None = None
    fins: dict[str, Float] | None = None
    propeller: dict[str, Any] | None = None
    # maneuvering
    beam_m: Float | None = None
    draft_m: Float | None = None
    maneuvering: ManeuveringSettings | None = None

    def check(self) -> None:
        if "max_deg" not in self.actuators or not 0 < float(self.actuators["max_deg"]) <= 60:
            raise ValueError("actuators.max_deg (the rudder limit, 0 < max <= 60 deg) is needed")
        own, other = ((FOSSEN_KEYS, MANEUVERING_KEYS) if self.family == "fossen6dof"
                      else (MANEUVERING_KEYS, FOSSEN_KEYS))
        stray = [k for k in other if getattr(self, k) is not None]
        if stray:
            raise ValueError(f"{', '.join(stray)}: not used by family {self.family} (remove them, "
                             f"or set family to the one they describe)")
        lacking = [k for k in own if getattr(self, k) is None]
        if lacking:
            raise ValueError(f"family {self.family} needs {', '.join(lacking)}")
        if self.family == "fossen6dof":
            unknown = self.unknown_mass_properties()
            if unknown:
                raise ValueError(
                    f"mass properties unknown ({', '.join(unknown)}): the fossen6dof family (the "
                    "simulator and the least-squares Fossen baseline) needs mass_kg, "
                    "inertia_kgm2.Ixx/Iyy/Izz and r_g_m; give them, or describe the vessel with "
                    "family: maneuvering, whose model is fitted without mass properties")

    def unknown_mass_properties(self) -> list[str]:
        """The mass properties given as null (or missing from inertia_kgm2)."""
        out = [k for k in ("mass_kg", "r_g_m") if getattr(self, k) is None]
        inertia = self.inertia_kgm2 or {}
        out += [f"inertia_kgm2.{k}" for k in INERTIA if inertia.get(k) is None]
        return out

