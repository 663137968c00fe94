"""Wall time to simulate the full manoeuvring set (conf/maneuvers/paper.yaml, 14 tests).

Prints the wall time, simulated seconds per wall second, and the same campaign run with the
term-by-term (readable) model derivative as the in-run reference. Target: all 14 tests < 10 s on
2 cores. Run from the repository root:  .venv/bin/python benchmarks/simulate.py [--repeat N]
"""

from __future__ import annotations

import argparse
import time
import warnings

from auvid.config import compose
from auvid.settings import from_section
from auvid.vehicle.campaign import run_campaign
from auvid.vehicle.model import FossenModel
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings


def campaign_seconds(params, specs, settings) -> tuple[float, float]:
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, facts = run_campaign(params, specs, settings)
    return time.perf_counter() - start, facts["simulated_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-reference", action="store_true")
    args = parser.parse_args()
    cfg = compose(["maneuvers=paper"])  # the stage's settings, the paper's 14 tests
    params = VehicleParams.from_section(cfg.vehicle)
    maneuvers = from_section(ManeuversSettings, cfg.maneuvers, "maneuvers")
    settings = CampaignSettings.of(maneuvers, from_section(SimulateSettings, cfg.simulate, "simulate"))
    specs = maneuvers.specs()
    walls = []
    for _ in range(args.repeat):
        wall, simulated = campaign_seconds(params, specs, settings)
        walls.append(wall)
    best = min(walls)
    print(f"tests: {len(specs)}, simulated: {simulated:.1f} s (model scale), RK4 step "
          f"{settings.max_step_s} s, output {settings.sample_rate_hz:g} Hz")
    print(f"fused derivative: best wall {best:.2f} s of {args.repeat} "
          f"({', '.join(f'{w:.2f}' for w in walls)}); {simulated / best:.0f} simulated s per wall s; "
          f"target < 10 s: {'met' if best < 10 else 'NOT met'}")
    if not args.no_reference:
        fused = FossenModel.derivative
        FossenModel.derivative = FossenModel.derivative_reference
        try:
            ref, _ = campaign_seconds(params, specs, settings)
        finally:
            FossenModel.derivative = fused
        print(f"reference (term-by-term derivative): wall {ref:.2f} s; "
              f"{simulated / ref:.0f} simulated s per wall s; fused / reference speed-up {ref / best:.2f}x")


if __name__ == "__main__":
    main()
