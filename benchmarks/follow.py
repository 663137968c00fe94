"""Wall time per simulated second of path following, for the physics and the learned plant.

    .venv/bin/python benchmarks/follow.py [--sim-s 60] [--models models] [--full]

For each plant: the six-current sweep (0-0.5 kn from 135 deg) is run as one batch for ``--sim-s``
simulated seconds on the paper's Table 9 route (or ``--route folder`` with waypoints.csv), and the
same plant is stepped bare (no guidance or control) for the same number of steps: the reference.
Printed: wall seconds per simulated second, the ratio closed loop / bare plant (the controller's
overhead), and the projected wall time of the whole sweep along the route (target < 60 s on 2 cores).
Each plant takes one step before it is timed (numba compiles the engine or loads it from its
cache, once per process); that first step is printed on its own.
The learned plant runs its few-row steps on the NumPy engine (``auvid.models.engine``); the row
``learned, torch`` is the same plant with every step on the torch module, in the same run.
``--full`` runs the whole sweep instead of projecting it. ``--stage`` also times the follow
stage's own learned batch (every ensemble it sails, ``follow.learned_method`` and
``follow.compare_methods`` on every seed, x the six currents, one grouped plant) on 1 and 2 torch
threads, against the layout before each method got its own stack (all ensembles in one
``StackedDTCN``, GRUs padded to the largest hidden size of any), in the same run, and checks that
both layouts step the same states. Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TABLE9 = np.array([[120, 165, 15], [140, 209, 20], [380, 484, 20], [400, 605, 40], [400, 814, 65],
                   [400, 836, 65], [410, 902, 70], [420, 913, 75], [420, 935, 75]], dtype=float)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim-s", type=float, default=60.0, help="simulated seconds per measurement")
    ap.add_argument("--models", default=str(REPO / "models"), help="trained models folder")
    ap.add_argument("--route", default=None, help="folder with waypoints.csv (default: Table 9)")
    ap.add_argument("--full", action="store_true", help="run the whole sweep along the route")
    ap.add_argument("--threads", type=int, default=1, help="torch threads of the plant sweep")
    ap.add_argument("--stage", action="store_true",
                    help="also time the follow stage's grouped learned batch (see above)")
    args = ap.parse_args(argv)

    import torch

    torch.set_num_threads(args.threads)
    import os

    os.chdir(REPO)
    from auvid.config import compose
    from auvid.control.following import current_vector, follow_route
    from auvid.control.plants import autopilot as fit_autopilot
    from auvid.control.plants import ensemble_plant, initial_state, physics_plant
    from auvid.control.route import read_route
    from auvid.control.settings import FollowSettings
    from auvid.settings import from_section
    from auvid.vehicle.params import VehicleParams
    from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings

    cfg = compose([])
    follow = from_section(FollowSettings, cfg.follow, "follow")
    vehicle = VehicleParams.from_section(cfg.vehicle)
    campaign = CampaignSettings.of(from_section(ManeuversSettings, cfg.maneuvers, "maneuvers"),
                                   from_section(SimulateSettings, cfg.simulate, "simulate"))
    waypoints = read_route(Path(args.route)).waypoints if args.route else TABLE9
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    route_s = length / vehicle.cruise_speed_mps * 1.1
    currents = np.stack([current_vector(v, 135.0, "from") for v in follow.currents.speeds_kn])
    physics = physics_plant(vehicle, campaign, follow)
    state0 = initial_state(follow.initial, waypoints, physics, vehicle.cruise_speed_mps)
    autopilot = fit_autopilot(follow.autopilot, vehicle, physics, state0)  # the stage's
    plants = {"physics": physics}
    learned, why = ensemble_plant(args.models, follow.learned_method, args.threads)
    if learned is not None:
        plants["learned"] = learned
        if getattr(learned.predictor, "engine", None) is not None:
            module, _ = ensemble_plant(args.models, follow.learned_method, args.threads)
            module.predictor.engine = None  # every batch on the torch module, as before the engine
            plants["learned, torch"] = module
    else:
        print(f"learned plant: skipped ({why})")

    sim_s = route_s if args.full else args.sim_s
    print(f"route {length:.0f} m (~{route_s:.0f} s at cruise speed); batch of {len(currents)} currents; "
          f"{'full sweep' if args.full else f'{sim_s:.0f} simulated s'} per plant; torch threads {args.threads}")
    print(f"{'plant':14s} {'dt':>6s} {'loop s/sim-s':>13s} {'bare s/sim-s':>13s} {'ratio':>6s} "
          f"{'sweep (proj.) s':>16s}")
    warm = {}
    for name, plant in plants.items():
        start = time.perf_counter()  # one step first: numba compiles the engine or loads its cache
        plant.current_ned = currents.copy()
        plant.reset(np.tile(state0, (len(currents), 1)), None)
        plant.step(np.zeros((len(currents), 2)))
        warm[name] = time.perf_counter() - start
        start = time.perf_counter()
        runs = follow_route(plant, waypoints, state0, currents, follow.los, autopilot, sim_s)
        loop = time.perf_counter() - start
        simulated = max(r.t_end for r in runs)
        n = int(round(simulated / plant.dt))
        plant.current_ned = currents.copy()
        plant.reset(np.tile(state0, (len(currents), 1)), None)
        start = time.perf_counter()
        for _ in range(n):
            plant.step(np.zeros((len(currents), 2)))
        bare = time.perf_counter() - start
        per_s = loop / max(simulated, 1e-9)
        print(f"{name:14s} {plant.dt:6.3f} {per_s:13.4f} {bare / max(simulated, 1e-9):13.4f} "
              f"{loop / max(bare, 1e-9):6.2f} {per_s * route_s:16.1f}"
              + ("" if not args.full else f"   statuses {[r.status for r in runs]}"))
    print("first step (set-up, not in the figures above): "
          + ", ".join(f"{k} {v:.2f} s" for k, v in warm.items()))
    if args.stage:
        stage_batch(args.models, follow, currents, state0, sim_s, route_s)
    return 0


def stage_batch(models, follow, currents, state0, sim_s: float, route_s: float) -> None:
    """The follow stage's grouped learned plant stepped bare for ``sim_s`` simulated seconds:
    per-method stacks (now) and one stack of every ensemble (before), 1 and 2 threads."""
    from auvid.control.plants import learned_members, learned_plant
    from auvid.models.ensemble import load_predictor
    from auvid.models.stack import StackedDTCN

    members = learned_members(follow, models, log=lambda *a: None)
    if not members:
        print("stage batch: no learned ensembles")
        return
    C = len(currents)
    rows = np.tile(currents, (len(members), 1))
    print(f"\nthe follow stage's learned batch: {len(members)} ensembles x {C} currents = "
          f"{len(rows)} rows, {sim_s:.0f} simulated s, bare steps")
    print(f"{'layout':34s} {'threads':>7s} {'ms/step':>8s} {'s/sim-s':>8s} {'route (proj.) s':>16s}")
    finals = {}
    for layout in ("one stack per method (now)", "one stack of all (before)"):
        for threads in (1, 2):
            plant = learned_plant(models, members, threads)
            pred = plant.predictor
            if layout.endswith("(before)"):
                every = [m for _, method, seed in members
                         for m in load_predictor(models, method, seed)[0].models]
                pred.stacks = [(list(range(len(members))), StackedDTCN(every).eval())]
            pred.set_groups(np.repeat(np.arange(len(members)), C))
            plant.current_ned = rows.copy()
            plant.reset(np.tile(state0, (len(rows), 1)), None)
            n = int(round(sim_s / plant.dt))
            rud = np.zeros((len(rows), 2))
            plant.step(rud)  # warm-up
            start = time.perf_counter()
            for _ in range(n):
                out = plant.step(rud)
            wall = time.perf_counter() - start
            finals[(layout, threads)] = out
            per_s = wall / (n * plant.dt)
            print(f"{layout:34s} {threads:7d} {wall / n * 1e3:8.2f} {per_s:8.3f} "
                  f"{per_s * route_s:16.1f}")
    ref = finals[("one stack per method (now)", 1)]
    worst = max(float(np.max(np.abs(v - ref))) for v in finals.values())
    print(f"largest state difference between the four after {n + 1} steps: {worst:.2e}")


if __name__ == "__main__":
    sys.exit(main())
