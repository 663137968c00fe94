"""Which tests can a trained model sail free? Every (method, seed) of a study's ``models/`` run
free over every test of its dataset, training and validation, with the logged rudders (as
``auvid evaluate`` sails them); prints one row per run that stopped early, with its step and
reason, and a count of the complete ones.

    python experiments/stop_reasons.py --study DIR [--methods mechanistic hybrid]
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> None:
    from auvid.data.schema import read_dataset
    from auvid.evaluation.freerun import free_run, test_arrays
    from auvid.models.ensemble import (
        EnsemblePlant,
        load_predictor,
        method_seeds,
        read_manifest,
        scaling_of,
    )

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=Path("."), help="a study folder (models/)")
    ap.add_argument("--methods", nargs="+", default=["mechanistic", "hybrid"])
    args = ap.parse_args()
    models = args.study / "models"
    meta = read_manifest(models)
    source = Path(meta["source"])
    if not source.is_absolute():
        source = args.study / source
    manifest, tables = read_dataset(source)
    names = [t.name for t in manifest.tests]
    print("| method | seed | test | split | stopped at step | reason |")
    print("| --- | --- | --- | --- | --- | --- |")
    complete = total = 0
    for method in args.methods:
        if method not in meta["methods"]:
            print(f"| {method} | - | - | - | - | not trained |")
            continue
        for seed in method_seeds(meta, method):
            pred = load_predictor(models, method, seed)[0]
            plant = EnsemblePlant(pred, meta["inputs"], meta["window"], meta["dt"],
                                  scaling_of(meta, method)[1], meta["dofs"], method,
                                  saturate_rudders=False)
            # every actuator the plant's models take (the propeller speed too, where they do)
            arrays = [test_arrays(tables[n], plant.actuators) for n in names]
            run = free_run(plant, [a[0] for a in arrays], [a[1] for a in arrays])
            for t, name in zip(manifest.tests, names, strict=True):
                i = names.index(name)
                total += 1
                if run.stop_step[i] is None:
                    complete += 1
                else:
                    print(f"| {method} | {seed if seed is not None else '-'} | {name} | "
                          f"{t.split} | {run.stop_step[i]} | {run.stop_reason[i][:120]} |")
    print(f"\n{complete} of {total} free runs complete ({', '.join(args.methods)}; "
          f"{len(names)} tests)")


if __name__ == "__main__":
    main()
