"""How exact is the port/starboard mirror prior on this vehicle? Mirror images vs simulated mirrors.

    python experiments/mirror.py [-- overrides]

For every horizontal-plane training test of the composed config (zigzags and turns) it simulates
the same test with the rudder mirrored (the first rudder's sign flipped) from the same trimmed
straight run, and compares it with the mirror image that ``train.mirror`` would add (v, p, r,
y, phi, psi and the heading rudder delta1 negated; ``auvid.models.training.mirrored``). A laterally
symmetric vehicle would give zero difference; the REMUS 100's propeller torque heels it and breaks
the symmetry. Printed per channel: RMS of (mirror image - simulated mirror) divided by the RMS of
the channel's variation in the test, per test and the median.
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings

import numpy as np

CHANNELS = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from auvid.config import compose
    from auvid.models.training import mirrored
    from auvid.settings import from_section
    from auvid.vehicle.campaign import run_campaign
    from auvid.vehicle.params import VehicleParams
    from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings

    cfg = compose(args.overrides)
    params = VehicleParams.from_section(cfg.vehicle)
    man = from_section(ManeuversSettings, cfg.maneuvers, "maneuvers")
    settings = CampaignSettings.of(man, from_section(SimulateSettings, cfg.simulate, "simulate"))
    specs = [s for s in man.specs() if s.split == "train" and s.kind in ("hzz", "turning")]
    flipped = [dataclasses.replace(s, name=f"{s.name}-flipped", rudder_deg=-s.rudder_deg)
               for s in specs]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results, facts = run_campaign(params, specs + flipped, settings)
    frames = {r.spec.name: r.frame for r in results}
    print(f"trim state: phi = {np.degrees(facts['trim_state']['phi']):.2f} deg (propeller heel; "
          f"its mirror image is {-np.degrees(facts['trim_state']['phi']):.2f} deg)")
    print(f"{'test':14s} " + " ".join(f"{c:>6s}" for c in CHANNELS))
    table = []
    for s in specs:
        image = mirrored({s.name: frames[s.name]})[f"{s.name}~mirror"]
        sim = frames[f"{s.name}-flipped"]
        n = min(len(image), len(sim))
        row = []
        for c in CHANNELS:
            a, b = image[c].to_numpy()[:n], sim[c].to_numpy()[:n]
            spread = np.sqrt(np.mean((b - b.mean()) ** 2))
            row.append(np.sqrt(np.mean((a - b) ** 2)) / spread if spread > 0 else np.nan)
        table.append(row)
        print(f"{s.name:14s} " + " ".join(f"{v:6.3f}" for v in row))
    med = np.nanmedian(np.array(table), axis=0)
    print(f"{'median':14s} " + " ".join(f"{v:6.3f}" for v in med))
    print("(RMS of mirror image - simulated mirror, over the RMS variation of the simulated mirror)")


if __name__ == "__main__":
    main()
