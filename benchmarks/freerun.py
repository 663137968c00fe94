"""Free-running accuracy of the six-DTCN ensemble for training-setting variants (an ablation).

    .venv/bin/python benchmarks/freerun.py [--params params.yaml] [--variant NAME OVERRIDE ...]...

Run from a study folder after `dvc repro` (it reads `paths.denoised` and, when present, `paths.truth`).
Each variant trains the six per-DOF DTCNs with the untuned hyperparameters and the variant's
Hydra overrides (on top of ``--params``), then simulates the validation manoeuvres free-running and
prints R2 per test and DOF against the denoised data and against the truth, plus the training wall
time. Nothing is written or logged. The reference variant ``as-configured`` (no overrides) is
always run first, in the same process, so the variants compare at the same machine load.

Example (the variants behind conf/train/default.yaml's choices):

    .venv/bin/python benchmarks/freerun.py \\
        --variant plain-target model.target_smoothing=1 \\
        --variant early-stop train.patience=5 \\
        --variant rollout train.rollout.epochs=3 train.rollout.lr_factor=0.3
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def run_variant(params: str, overrides: list[str]) -> tuple[dict, float]:
    import torch

    from auvid.config import load_params
    from auvid.data.schema import STATE, read_dataset
    from auvid.evaluation.accuracy import predict_all
    from auvid.evaluation.metrics import r2
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.training import default_hparams, fit_dof, prepare_dof_data

    cfg = load_params(params, overrides)
    torch.set_num_threads(int(cfg.train.num_threads))
    start = time.perf_counter()
    datas = {d: prepare_dof_data(cfg, d) for d in cfg.train.dofs}
    first = next(iter(datas.values()))
    models = {d: fit_dof(cfg, d, default_hparams(cfg), datas[d]).model for d in first.dofs}
    wall = time.perf_counter() - start
    _, val = read_dataset(Path(first.source), split="validation")
    refs = {"denoised": val}
    truth_dir = Path(cfg.paths.truth)
    if (truth_dir / "manifest.json").is_file():
        refs["truth"] = read_dataset(truth_dir, split="validation")[1]
    meta = {"inputs": first.inputs, "window": first.window, "dt": first.dt, "dofs": first.dofs,
            "envelope": first.envelope.to_dict()}
    pred = DTCNPredictor("dtcn", [models[d] for d in first.dofs], first.dofs, first.scaler,
                         first.target)
    free = predict_all({"dtcn": pred}, meta, val, ["free-running"])["dtcn"]
    W = first.window
    scores = {}
    for ref, tables in refs.items():
        for n, frame in tables.items():
            sim = free[n].free
            for d in first.dofs:
                y, y_hat = frame[d].to_numpy(float)[W:], sim[W:, STATE.index(d)]
                ok = np.isfinite(y_hat)
                scores[(ref, n, d)] = r2(y[ok], y_hat[ok]) if ok.sum() > 1 else float("nan")
    return scores, wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--set", nargs="*", default=[], help="overrides for every variant (budgets)")
    ap.add_argument("--variant", nargs="+", action="append", default=[],
                    metavar=("NAME", "OVERRIDE"), help="a name and its Hydra overrides")
    args = ap.parse_args(argv)
    variants = [("as-configured", [])] + [(v[0], v[1:]) for v in args.variant]
    results = {}
    for name, overrides in variants:
        scores, wall = run_variant(args.params, [*args.set, *overrides])
        results[name] = scores
        print(f"{name}: {' '.join(overrides) or '(params as given)'}: six DTCNs trained in "
              f"{wall:.0f} s", flush=True)
    keys = sorted(next(iter(results.values())))
    print("\nfree-running R2 (reference, test, DOF) per variant")
    print("reference  test        dof  " + "  ".join(f"{n:>14s}" for n in results))
    for k in keys:
        print(f"{k[0]:10s} {k[1]:11s} {k[2]:3s}  "
              + "  ".join(f"{results[n][k]:14.3f}" for n in results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
