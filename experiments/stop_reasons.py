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
    from auvid.evaluation.accuracy import predict_all
    from auvid.models.ensemble import load_predictor, method_seeds, read_manifest, scaling_of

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
    split = {t.name: t.split for t in manifest.tests}
    print("| method | seed | test | split | stopped at step | reason |")
    print("| --- | --- | --- | --- | --- | --- |")
    for method in args.methods:
        if method not in meta["methods"]:
            print(f"| {method} | - | - | - | - | not trained |")
    predictors = {(m, seed): (load_predictor(models, m, seed)[0], scaling_of(meta, m)[1])
                  for m in args.methods if m in meta["methods"] for seed in method_seeds(meta, m)}
    # the free runs of `auvid evaluate` (every actuator a plant takes, rudders as logged), over
    # the training tests too
    runs = predict_all(predictors, meta, tables, ["free-running"], saturate_rudders=False)
    complete = total = 0
    for (method, seed), per_test in runs.items():
        for name, p in per_test.items():
            total += 1
            if p.stop_step is None:
                complete += 1
            else:
                print(f"| {method} | {seed if seed is not None else '-'} | {name} | "
                      f"{split[name]} | {p.stop_step} | {p.stop_reason[:120]} |")
    print(f"\n{complete} of {total} free runs complete ({', '.join(args.methods)}; "
          f"{len(tables)} tests)")


if __name__ == "__main__":
    main()
