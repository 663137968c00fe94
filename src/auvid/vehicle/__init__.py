"""Fossen 6-DOF vehicle model, parameters, manoeuvres and sensor noise.

Modules (pure numpy, no MLflow/DVC/Hydra):

* ``kinematics`` - ``Rzyx``, ``Tzyx``, ``J``, ``eta_dot`` (Fossen 2021, Ch. 2), batched.
* ``vessel`` - ``Vessel``, the typed settings of ``conf/vehicle/*.yaml`` (numpy-free).
* ``params`` - ``VehicleParams.from_vessel``, the physics of a ``fossen6dof`` vessel:
  ``mass_matrix()``, ``rigid_body_mass_matrix()``, ``added_mass_matrix()``, ``coefficients()``.
* ``model`` - ``FossenModel`` (paper Eq. 5, RK4), ``TERMS``/``regressors`` (the linear-in-parameters
  hydrodynamic force, for a least-squares baseline), ``coriolis``, ``restoring``, propeller.
* ``simulator`` - ``PhysicsPlant`` (implements ``plant.Plant``, batched), ``integrate``, ``trim_state``.
* ``maneuvers`` - ``ManeuverSpec``, ``time_scale``, ``zigzag_metrics``, ``turning_metrics``,
  ``maneuver_metrics`` (Table 7 quantities).
* ``noise`` - white + Gauss-Markov sensor noise.
* ``campaign`` - ``run_campaign``: a list of manoeuvres -> schema tables + metrics.
"""
