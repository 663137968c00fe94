"""Fossen 6-DOF vehicle model, parameters, manoeuvres and sensor noise."""
