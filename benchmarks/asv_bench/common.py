"""Set-up shared by the benchmarks: generated windows, a small trained DTCN ensemble, its plant.

Everything is generated in the process (nothing is read but the repository's ``conf/`` YAML for
the physics plant), and each set-up takes seconds. The sizes are those of ``benchmarks/train.py``:
the paper's Table 5 DTCNs (neurons, attention keys) over 10 inputs and a window of 10 samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"
THREADS = 2  # the project's machine: 2 cores (torch threads of every benchmark)
SIZES = [(13, 3), (35, 10), (10, 2), (17, 24), (35, 14), (40, 3)]  # Table 5 (neurons, keys)
INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]
DT = 0.04  # 25 Hz
# the paper's Table 9 route (x, y, depth) [m]
TABLE9 = np.array([[120, 165, 15], [140, 209, 20], [380, 484, 20], [400, 605, 40], [400, 814, 65],
                   [400, 836, 65], [410, 902, 70], [420, 913, 75], [420, 935, 75]], dtype=float)


def table5_configs(n_models: int = 6) -> list:
    from auvid.models.dtcn import DTCNConfig

    return [DTCNConfig(n_inputs=10, window=10, neurons=h, keys=k) for h, k in SIZES[:n_models]]


def windows(n: int, n_models: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` generated training windows (n, 10, 10) and one-step targets (n, n_models)."""
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 10, 10)).astype(np.float32),
            rng.normal(size=(n, n_models)).astype(np.float32))


def setup_cache() -> list[dict]:
    """asv's set-up cache of the modules that step an ensemble: the weights of the six Table 5
    DTCNs, each trained 20 Adam steps (batch 128, one thread) on generated windows. It runs once
    per environment and commit; every benchmark of those modules gets its result as its first
    argument (``ensemble(weights)``). A trained model's step costs what any trained model's does."""
    import torch

    from auvid.models.dtcn import DTCN

    torch.set_num_threads(1)
    torch.manual_seed(0)
    steps = 20
    x, y = (torch.as_tensor(a) for a in windows(128 * steps))
    weights = []
    for i, cfg in enumerate(table5_configs()):
        model = DTCN(cfg).train()
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)
        for idx in torch.arange(len(x)).split(128):
            opt.zero_grad()
            torch.nn.functional.mse_loss(model(x[idx]), y[idx, i]).backward()
            opt.step()
        weights.append({k: v.detach().clone() for k, v in model.state_dict().items()})
    return weights


setup_cache.timeout = 300


def ensemble(weights: list[dict]) -> list:
    """The six trained DTCNs of ``setup_cache``'s weights, in eval mode."""
    from auvid.models.dtcn import DTCN

    models = []
    for cfg, state in zip(table5_configs(), weights, strict=True):
        model = DTCN(cfg)
        model.load_state_dict(state)
        models.append(model.eval())
    return models


def ensemble_plant(models: list, engine: bool = True):
    """A batched ``EnsemblePlant`` of ``models`` over the six DOFs; outputs scaled to 1e-3 (small
    increments per step) and an envelope no benchmark leaves."""
    from auvid.data.schema import STATE
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.ensemble import EnsemblePlant
    from auvid.models.features import Envelope, Scaler

    scaler = Scaler(np.zeros(10), np.ones(10), np.zeros(6), np.full(6, 1e-3))
    env = Envelope(INPUTS, np.full(10, -1e9), np.full(10, 1e9), 0.0, np.full(10, -0.35),
                   np.full(10, 0.35))
    predictor = DTCNPredictor("dtcn", models, list(STATE[:6]), scaler, "increment", engine=engine)
    plant = EnsemblePlant(predictor, INPUTS, 10, DT, env, list(STATE[:6]))
    plant.batched = True
    return plant


def start_state(rows: int) -> np.ndarray:
    state = np.zeros((rows, 12))
    state[:, 0] = 1.5
    return state


def follow_setting():
    """The follow stage's settings, the REMUS 100 and its physics plant, from ``conf/``."""
    from omegaconf import OmegaConf

    from auvid.control.plants import physics_plant
    from auvid.control.settings import FollowSettings
    from auvid.settings import from_section
    from auvid.vehicle.params import VehicleParams
    from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings

    follow = from_section(FollowSettings, OmegaConf.load(CONF / "follow/default.yaml"), "follow")
    vehicle = VehicleParams.load(CONF / "vehicle/remus100.yaml")
    campaign = CampaignSettings.of(
        from_section(ManeuversSettings, OmegaConf.load(CONF / "maneuvers/paper.yaml"), "maneuvers"),
        from_section(SimulateSettings, OmegaConf.load(CONF / "simulate/default.yaml"), "simulate"))
    return follow, vehicle, physics_plant(vehicle, campaign, follow)


def random_grid(size: int, density: float = 0.1, seed: int = 0):
    """A ``size``^3 voxel map with ``density`` of its voxels blocked at random, corner to corner
    (``benchmarks/planning.py``'s problem)."""
    blocked = np.random.default_rng(seed).random((size, size, size)) < density
    start, goal = (0, 0, 0), (size - 1,) * 3
    blocked[start] = blocked[goal] = False
    return blocked, start, goal
