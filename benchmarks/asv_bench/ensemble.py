"""The identified ensemble as a simulator: ``EnsemblePlant`` steps on the NumPy engine
(``auvid.models.engine``) and on the torch module (``DTCNPredictor(engine=False)``)."""

from __future__ import annotations

import numpy as np

from . import common
from .common import THREADS, ensemble, ensemble_plant, start_state

# asv runs it once per environment and commit (shared with the other module that steps an
# ensemble); its trained weights are the first argument of every set-up and benchmark here
setup_cache = common.setup_cache

FREE_RUN_STEPS = 500  # 20 simulated s at 25 Hz


class EnsembleStep:
    """One free-running step of the six trained Table 5 DTCNs (one row: one simulation; six rows:
    the follow stage's six currents), 2 torch threads; NumPy's BLAS on its default threads (as the
    follow stage runs it) or on one (``threadpoolctl``: its small products need no more, and on a
    busy machine its threads wait for each other)."""

    params = (["numpy", "torch"], [1, 6], ["default", "1"])
    param_names = ["engine", "rows", "blas_threads"]
    timeout = 300

    def setup(self, weights, engine, rows, blas_threads):
        import torch
        from threadpoolctl import threadpool_limits

        if engine == "torch" and blas_threads == "1":
            raise NotImplementedError  # NumPy's BLAS only: asv shows n/a
        torch.set_num_threads(THREADS)
        self.limits = threadpool_limits(1, user_api="blas") if blas_threads == "1" else None
        self.plant = ensemble_plant(ensemble(weights), engine=engine == "numpy")
        self.plant.reset(start_state(rows))
        self.rudders = np.zeros((rows, 2))
        self.rudders[:, 0] = 0.1
        for _ in range(5):  # the engine's first call loads its numba cache (or compiles it)
            self.plant.step(self.rudders)

    def time_step(self, weights, engine, rows, blas_threads):
        self.plant.step(self.rudders)

    def teardown(self, weights, engine, rows, blas_threads):
        if getattr(self, "limits", None) is not None:
            self.limits.restore_original_limits()


class FreeRun:
    """A 20 s free run at 25 Hz (500 steps, one row, the rudder switching sides), from reset."""

    params = ["numpy", "torch"]
    param_names = ["engine"]
    number = 1
    repeat = (3, 10, 30.0)
    warmup_time = 0.0
    timeout = 300

    def setup(self, weights, engine):
        import torch

        torch.set_num_threads(THREADS)
        self.plant = ensemble_plant(ensemble(weights), engine=engine == "numpy")
        self.state = start_state(1)
        self.rudders = [np.array([[0.1 * np.sign(np.sin(k / 100)), 0.0]])
                        for k in range(FREE_RUN_STEPS)]
        self.plant.reset(self.state)
        self.plant.step(self.rudders[0])

    def time_free_run(self, weights, engine):
        self.plant.reset(self.state)
        for rud in self.rudders:
            self.plant.step(rud)
