"""How well do the records themselves match the truth? The ceiling of any model learnt from them.

    python benchmarks/record_ceiling.py [--study DIR] [--split validation] [-- overrides]

In the study folder DIR (after ``make study``: data/raw, data/denoised, data/truth) it scores the
measured record (``raw``) and the denoised one against the clean simulated truth, per test and DOF,
with the numbers Table 6 uses against the truth: R2, the mean offset (record minus truth) and the
truth's standard deviation. An offset in the record (the simulated sensor's drifting bias, which
wavelet thresholding does not remove) is an error a model identified from it learns too; a model
can still beat its record's R2 where the offsets of the training tests differ. Channels that
hardly move in a test (the truth's standard deviation a small fraction of its largest over the
tests) are left out, as Table 6 leaves them out (``auvid.evaluation.accuracy.moving_dofs``).
"""

from __future__ import annotations

import argparse
import os

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=".")
    ap.add_argument("--split", default="validation")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from auvid.config import compose
    from auvid.data.schema import read_dataset
    from auvid.evaluation.accuracy import moving_dofs
    from auvid.evaluation.metrics import r2

    os.chdir(args.study)
    cfg = compose(args.overrides)
    _, truth = read_dataset(cfg.paths.truth, split=args.split)
    records = {"raw": read_dataset(cfg.paths.raw, split=args.split)[1],
               "denoised": read_dataset(cfg.paths.denoised, split=args.split)[1]}
    dofs = [d for d in ("u", "v", "w", "p", "q", "r") if all(d in t for t in truth.values())]
    moves = moving_dofs(truth, dofs)
    print(f"{'test':14s} {'dof':4s} {'R2 raw':>8s} {'R2 denoised':>12s} {'offset':>10s} "
          f"{'truth std':>10s}")
    for test, ref in truth.items():
        for d in dofs:
            if not moves[(test, d)]:
                continue
            y = ref[d].to_numpy(float)
            raw, den = (records[k][test][d].to_numpy(float) for k in ("raw", "denoised"))
            print(f"{test:14s} {d:4s} {r2(y, raw):8.3f} {r2(y, den):12.3f} "
                  f"{np.mean(den - y):+10.4f} {y.std():10.4f}")


if __name__ == "__main__":
    main()
