"""Constant-fin step responses of the identified ensemble against the physics plant.

    .venv/bin/python experiments/step_response.py [--params params.yaml] [--method dbo-dtcn]
        [--fin delta2] [--deg -20 -10 10 20] [--seconds 2 5 10 20]

Run from a study folder after `dvc repro` (it reads `paths.models`). From the trimmed straight run
at 10 m both plants hold one fin at each angle (the other at zero) and the script prints pitch,
heave, pitch rate and depth (delta2) or heading change, yaw rate and sway (delta1) at the given
times. A learned model whose steady pitch under a held stern plane falls far short of the physics
plant's cannot follow a descending leg (this is what the extra vertical zigzags of
conf/maneuvers/default.yaml fix). A state outside the ensemble's training envelope ends that row.
"""

from __future__ import annotations

import argparse

import numpy as np


def main(argv: list[str] | None = None) -> int:
    from auvid.config import PathSettings, load_params
    from auvid.control.following import hold_states
    from auvid.control.plants import ensemble_plant, physics_plant
    from auvid.control.settings import FollowSettings
    from auvid.settings import from_section
    from auvid.vehicle.params import VehicleParams
    from auvid.vehicle.plant import PlantDiverged
    from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--method", default="dbo-dtcn")
    ap.add_argument("--fin", choices=["delta1", "delta2"], default="delta2")
    ap.add_argument("--deg", type=float, nargs="+", default=[-20.0, -10.0, 10.0, 20.0])
    ap.add_argument("--seconds", type=float, nargs="+", default=[2.0, 5.0, 10.0, 20.0])
    args = ap.parse_args(argv)
    cfg = load_params(args.params)
    follow = from_section(FollowSettings, cfg.follow, "follow")
    campaign = CampaignSettings.of(from_section(ManeuversSettings, cfg.maneuvers, "maneuvers"),
                                   from_section(SimulateSettings, cfg.simulate, "simulate"))
    physics = physics_plant(VehicleParams.from_section(cfg.vehicle),
                            campaign, follow)
    models = from_section(PathSettings, cfg.paths, "paths").models
    learned, why = ensemble_plant(models, args.method, follow.num_threads)
    if learned is None:
        raise SystemExit(f"no identified ensemble: {why}")
    state0 = np.asarray(physics.trim_state(10.0), dtype=float).copy()
    fin = 0 if args.fin == "delta1" else 1
    print(f"{args.fin} held from the trimmed straight run ({args.method} ensemble vs physics)")
    for deg in args.deg:
        rudders = np.zeros(2)
        rudders[fin] = np.deg2rad(deg)
        for name, plant in (("physics", physics), (args.method, learned)):
            times = sorted(args.seconds)
            try:
                track = hold_states(plant, state0, rudders, times[-1])
            except PlantDiverged as exc:
                print(f"  {deg:+6.1f} deg {name:9s} left its envelope: {exc}")
                continue
            cells = []
            # the state at t is the one after round(t / dt) steps
            states = [track[max(int(round(t / plant.dt)) - 1, 0)] for t in times]
            for t, s in zip(times, states, strict=True):
                if fin == 1:
                    cells.append(f"t={t:4.0f} s theta {np.rad2deg(s[10]):+6.1f} deg w {s[2]:+.3f} "
                                 f"q {s[4]:+.3f} z {s[8]:6.2f}")
                else:
                    cells.append(f"t={t:4.0f} s dpsi {np.rad2deg(s[11] - state0[11]):+7.1f} deg "
                                 f"r {s[5]:+.3f} v {s[1]:+.3f}")
            print(f"  {deg:+6.1f} deg {name:9s} " + " | ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
