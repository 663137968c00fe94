"""Path following: 3D LOS guidance, PID heading/pitch autopilots and a plant-agnostic loop."""
