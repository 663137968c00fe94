"""How well do the records themselves match the truth? The ceiling of any model learnt from them.

    python experiments/record_ceiling.py [--study DIR] [--split validation] [--increments]
                                         [-- overrides]

In the study folder DIR (after ``make study``: data/raw, data/denoised, data/truth) it scores the
measured record (``raw``) and the denoised one against the clean simulated truth, per test and DOF,
with the numbers Table 6 uses against the truth: R2, the mean offset (record minus truth) and the
truth's standard deviation. An offset in the record (the simulated sensor's drifting bias, which
wavelet thresholding does not remove) is an error a model identified from it learns too; a model
can still beat its record's R2 where the offsets of the training tests differ. Channels that
hardly move in a test (the truth's standard deviation a small fraction of its largest over the
tests) are left out, as Table 6 leaves them out (``auvid.evaluation.accuracy.moving_dofs``).

``--increments`` scores instead what the DTCNs are trained on: the increment target (the central
difference of half-width ``model.target_smoothing``, ``auvid.models.features.windows_of_test``)
of the denoised record, per DOF over all tests of the split (default then: train): its noise
(against the truth's target of the same smoothing), its whole error (against the truth's plain
one-step increment, what a perfect model would predict; the smoothing adds a bias on fast motions)
and that error over the truth increment's standard deviation. A ratio near or above 1 means the
one-step target of that DOF is mostly error, which a model can fit only by averaging over many
windows.
"""

from __future__ import annotations

import argparse
import os

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=".")
    ap.add_argument("--split", default=None, help="default: validation (train with --increments)")
    ap.add_argument("--increments", action="store_true",
                    help="score the one-step increment targets instead of the records")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from auvid.config import compose
    from auvid.data.schema import read_dataset
    from auvid.evaluation.accuracy import moving_dofs
    from auvid.evaluation.metrics import r2

    os.chdir(args.study)
    cfg = compose(args.overrides)
    split = args.split or ("train" if args.increments else "validation")
    _, truth = read_dataset(cfg.paths.truth, split=split)
    dofs = [d for d in ("u", "v", "w", "p", "q", "r") if all(d in t for t in truth.values())]
    if args.increments:
        increments(truth, read_dataset(cfg.paths.denoised, split=split)[1], dofs,
                   int(cfg.model.target_smoothing))
        return
    records = {"raw": read_dataset(cfg.paths.raw, split=split)[1],
               "denoised": read_dataset(cfg.paths.denoised, split=split)[1]}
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


def increments(truth: dict, denoised: dict, dofs: list[str], smoothing: int) -> None:
    """Print the increment target's error against the truth's spread: its noise (against the
    truth's target of the same smoothing) and its whole error (against the truth's plain one-step
    increment, which adds the smoothing's bias on fast motions)."""
    from auvid.models.features import windows_of_test

    def target(frame, test: str, h: int) -> np.ndarray:
        # window 1: every row's target; the inputs do not matter here
        return windows_of_test(frame, dofs, dofs, 1, test, smoothing=h).increment

    den = np.concatenate([target(denoised[t], t, smoothing) for t in truth])
    same = np.concatenate([target(f, t, smoothing) for t, f in truth.items()])
    plain = np.concatenate([target(f, t, 1) for t, f in truth.items()])
    rms_n = np.sqrt(np.mean((den - same) ** 2, 0))
    rms_w, std = np.sqrt(np.mean((den - plain) ** 2, 0)), plain.std(0)
    print(f"increment target (smoothing {smoothing}) of the denoised record over {len(truth)} "
          f"tests, {len(den)} rows, against the truth's one-step increment (std)")
    print(f"{'dof':4s} {'truth std':>10s} {'noise rms':>10s} {'error rms':>10s} {'error/std':>10s}")
    for j, d in enumerate(dofs):
        print(f"{d:4s} {std[j]:10.2e} {rms_n[j]:10.2e} {rms_w[j]:10.2e} {rms_w[j] / std[j]:10.2f}")


if __name__ == "__main__":
    main()
