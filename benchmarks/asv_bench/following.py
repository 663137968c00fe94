"""Path following (``auvid.control``): the follow stage's closed loop, LOS guidance and the PID
autopilot, on the paper's Table 9 route with the six currents batched."""

from __future__ import annotations

import numpy as np

from . import common
from .common import TABLE9, THREADS, ensemble, ensemble_plant, follow_setting

# asv runs it once per environment and commit (shared with the other module that steps an
# ensemble); its trained weights are the first argument of every set-up and benchmark here
setup_cache = common.setup_cache

SIM_S = 10.0


class Follow:
    """``SIM_S`` simulated seconds of the six-current sweep (0-0.5 kn from 135 deg) on the physics
    plant (the Fossen simulator) or on a trained six-DTCN ensemble (``EnsemblePlant``, NumPy
    engine); the autopilot is fitted on the physics plant, as the stage does."""

    params = ["physics", "learned"]
    param_names = ["plant"]
    number = 1
    repeat = (2, 5, 30.0)
    warmup_time = 0.0
    timeout = 300

    def setup(self, weights, plant):
        import torch

        from auvid.control.following import current_vector, follow_route
        from auvid.control.plants import autopilot, initial_state

        torch.set_num_threads(THREADS)
        self.follow_route = follow_route
        follow, vehicle, physics = follow_setting()
        self.follow = follow
        self.currents = np.stack([current_vector(v, 135.0, "from")
                                  for v in follow.currents.speeds_kn])
        self.state0 = initial_state(follow.initial, TABLE9, physics, vehicle.cruise_speed_mps)
        self.autopilot = autopilot(follow.autopilot, vehicle, physics, self.state0)
        self.plant = physics if plant == "physics" else ensemble_plant(ensemble(weights))
        self.plant.current_ned = self.currents.copy()
        self.plant.reset(np.tile(self.state0, (len(self.currents), 1)), None)
        self.plant.step(np.zeros((len(self.currents), 2)))  # numba: loads its cache or compiles

    def time_follow(self, weights, plant):
        self.follow_route(self.plant, TABLE9, self.state0, self.currents, self.follow.los,
                          self.autopilot, SIM_S)
