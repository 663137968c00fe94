"""Fit the surface ship's manoeuvring model to an imported dataset; score it one step and free running.

    python experiments/maneuvering.py --data data/imported --vehicle conf/vehicle/kvlcc2.yaml
        [--dofs u,v,r] [--save maneuvering.json]

For MARIN's KVLCC2 tests: `auvid import importer=kvlcc2_marin` first (conf/importer/kvlcc2_marin.yaml
says where the logs come from). The model (auvid.models.maneuvering, terms from the vessel's
`maneuvering` section) is fitted on the dataset's training tests by least squares; then, per test:

* one step: R2 of the next velocities (and of persistence, nu_{k+1} = nu_k, the floor every
  one-step score must beat) and R2 of the accelerations the fit targets (central differences);
* free running: the model fed its own predictions over the whole test with the recorded rudder
  and propeller, R2 per DOF and of the heading, the steps it completed (and why it stopped), and
  the test's manoeuvre metrics (zigzag overshoots; turning advance, tactical diameter and steady
  turn rate) from the free run beside the data's.

`--dofs u,v,r` fits the 3-DOF surge-sway-yaw model (terms with p or phi dropped). Times are wall
times on this machine, with the free run's simulated seconds per wall second as the ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    import yaml

    from auvid.data.schema import read_dataset
    from auvid.evaluation.metrics import r2
    from auvid.models.maneuvering import (
        derivative_target,
        fit_maneuvering,
        free_run,
        parse_term,
        save_maneuvering,
        state_of,
    )
    from auvid.settings import from_section
    from auvid.vehicle.maneuvers import maneuver_metrics
    from auvid.vehicle.vessel import Vessel

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="data/imported")
    ap.add_argument("--vehicle", default="conf/vehicle/kvlcc2.yaml")
    ap.add_argument("--dofs", default=None, help="comma-separated subset, e.g. u,v,r")
    ap.add_argument("--save", default=None, help="write the fitted coefficients (JSON) here")
    args = ap.parse_args(argv)

    vessel = from_section(Vessel, yaml.safe_load(Path(args.vehicle).read_text()), "vehicle")
    if vessel.maneuvering is None:
        raise SystemExit(f"{args.vehicle}: family {vessel.family} has no manoeuvring model")
    manifest, tables = read_dataset(Path(args.data))
    dofs = [d for d in manifest.dofs if d in vessel.maneuvering.terms]
    if args.dofs:
        dofs = [d for d in dofs if d in args.dofs.split(",")]
    terms = {d: tuple(t for t in vessel.maneuvering.terms[d]
                      if "p" in dofs or not parse_term(t).variables & {"p", "phi"}) for d in dofs}
    settings = dataclasses.replace(vessel.maneuvering, terms=terms)
    dt = 1.0 / manifest.sample_rate_hz
    train = [tables[n] for n in manifest.names("train")]
    start = time.perf_counter()
    model = fit_maneuvering(train, dofs, settings, vessel.length_m, vessel.gravity, dt)
    fit_s = time.perf_counter() - start
    print(f"{vessel.name}: {len(dofs)}-DOF manoeuvring model ({', '.join(dofs)}; "
          f"{sum(len(t) for t in terms.values())} coefficients) fitted on "
          f"{len(train)} training tests ({sum(len(t) for t in train)} samples at "
          f"{manifest.sample_rate_hz:.3f} Hz) in {fit_s:.2f} s")
    if args.save:
        save_maneuvering(model, Path(args.save))
        print(f"coefficients -> {args.save}")
    cols = [*dofs, "psi"]
    print("\none step (R2 of the next value: model / persistence; R2 of the acceleration: model)")
    print(f"{'test':30s} {'split':10s} " + " ".join(f"{d:>19s}" for d in dofs))
    for name, frame in tables.items():
        state = state_of(frame)
        idx = [["u", "v", "w", "p", "q", "r"].index(d) for d in dofs]
        n = frame["n"].to_numpy() if "n" in frame.columns else None
        nxt = model.predict(None, state[:-1], frame[["delta1", "delta2"]].to_numpy()[:-1],
                            None if n is None else n[:-1])
        ks, acc = derivative_target(state[:, idx], dt, settings.derivative_halfwidth)
        fitted = model.nu_dot(state[ks], frame["delta1"].to_numpy()[ks], None if n is None else n[ks])
        cells = []
        for i in range(len(dofs)):
            y = state[1:, idx[i]]
            cells.append(f"{r2(y, nxt[:, i]):.5f}/{r2(y, state[:-1, idx[i]]):.5f} "
                         f"{r2(acc[:, i], fitted[:, i]):6.3f}")
        print(f"{name:30s} {manifest.test(name).split:10s} " + " ".join(f"{c:>19s}" for c in cells))
    print("\nfree running (R2 per DOF and heading over the whole test; steps completed)")
    print(f"{'test':30s} {'split':10s} " + " ".join(f"{c:>7s}" for c in cols)
          + f" {'steps':>13s}  manoeuvre metrics: data / free run")
    simulated = wall = 0.0
    for name, frame in tables.items():
        info = manifest.test(name)
        start = time.perf_counter()
        run = free_run(model, frame)
        wall += time.perf_counter() - start
        simulated += run.steps * dt
        k = run.steps + 1
        scores = " ".join(f"{r2(frame[c].to_numpy()[:k], run.frame[c].to_numpy()[:k]):7.3f}"
                          for c in cols)
        metrics = _metrics(maneuver_metrics, frame, run.frame, info, k)
        steps = f"{run.steps}/{len(frame) - 1}"
        print(f"{name:30s} {info.split:10s} {scores} {steps:>13s}  {metrics}"
              + (f"\n{'':41s}stopped: {run.stopped}" if run.stopped else ""))
    print(f"\nfree runs: {simulated:.0f} s simulated in {wall:.2f} s wall "
          f"({simulated / max(wall, 1e-9):.0f} simulated s per wall s)")
    return 0


def _metrics(maneuver_metrics, data, sim, info, rows: int) -> str:
    if info.kind not in ("hzz", "turning"):
        return ""
    keys = ((("first_overshoot_deg", "1st overshoot deg"), ("second_overshoot_deg", "2nd overshoot deg"))
            if info.kind == "hzz" else
            (("advance_m", "advance m"), ("tactical_diameter_m", "tactical diameter m"),
             ("steady_turn_rate_deg_s", "steady turn deg/s")))
    sim = sim.iloc[:rows].assign(delta1=data["delta1"].to_numpy()[:rows])
    if "v" not in sim.columns:
        sim = sim.assign(v=data["v"].to_numpy()[:rows])
    ref, got = (maneuver_metrics(f, info.kind, info.check_deg) for f in (data.iloc[:rows], sim))
    return ", ".join(f"{label} {_fmt(ref.get(k))} / {_fmt(got.get(k))}" for k, label in keys)


def _fmt(value) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.3g}"


if __name__ == "__main__":
    raise SystemExit(main())
