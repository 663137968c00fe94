"""Which DTCN samples: the input set, the window length and the one-step target (formerly
``benchmarks/train.py inputs|window|target``).

    python experiments/dtcn_samples.py inputs --study DIR [--dofs w q] [--epochs 6]
    python experiments/dtcn_samples.py window --study DIR [--windows 5 10 20]
    python experiments/dtcn_samples.py target --study DIR

In the study folder DIR (conf/ and data/denoised, after ``make study``) each variant trains the
six DTCNs' ``--dofs`` with the untuned hyperparameters on the study's training tests (seed 0,
``--epochs`` epochs) and prints their early-stopping RMSE (physical units) and wall time:

* ``inputs``: the 6 body velocities + 2 rudders (8), + pitch (9), + roll and pitch (10, the
  default ``model.inputs``);
* ``window``: ``model.window`` of each ``--windows`` samples (25 Hz);
* ``target``: ``model.target`` increment (nu_{k+1} - nu_k, the default) against next (nu_{k+1}).
"""

from __future__ import annotations

import argparse
import os
import time

INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]


def experiment(kind: str, study: str, dofs: list[str], epochs: int, windows: list[int]) -> None:
    import torch

    from auvid.config import compose
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.models.training import FitSettings, ModelSpec, fit, prepare
    from auvid.settings import from_section

    os.chdir(study)
    if kind == "inputs":
        variants = {
            "6 nu + 2 rudders (8)": ["u", "v", "w", "p", "q", "r", "delta1", "delta2"],
            "6 nu + theta + 2 rudders (9)": ["u", "v", "w", "p", "q", "r", "theta", "delta1",
                                             "delta2"],
            "6 nu + phi, theta + 2 rudders (10)": INPUTS,
        }
        overrides = {k: [f"model.inputs=[{','.join(v)}]"] for k, v in variants.items()}
    elif kind == "window":
        overrides = {f"window {w}": [f"model.window={w}"] for w in windows}
    else:
        overrides = {"target increment": ["model.target=increment"],
                     "target next": ["model.target=next"]}
    print(f"{kind} experiment: early-stopping RMSE (physical units), {epochs} epochs, seed 0")
    for label, ov in overrides.items():
        cfg = compose([*ov, f"train.epochs={epochs}"])
        model = from_section(ModelSettings, cfg.model, "model")
        train = from_section(TrainSettings, cfg.train, "train")
        torch.set_num_threads(train.num_threads)
        data = prepare(cfg.paths.denoised, model, train)
        start = time.perf_counter()
        res = fit([ModelSpec(d, model.default_hparams(), 0) for d in dofs], data, model,
                  FitSettings.from_train(train, 0))
        print(f"  {label:36s} " + "  ".join(f"{r.dof}: {r.val_rmse:.3e}" for r in res)
              + f" ({time.perf_counter() - start:.0f} s)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["inputs", "window", "target"])
    ap.add_argument("--study", default=".")
    ap.add_argument("--dofs", nargs="+", default=["w", "q"])
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--windows", nargs="+", type=int, default=[5, 10, 20])
    args = ap.parse_args()
    experiment(args.what, args.study, args.dofs, args.epochs, args.windows)


if __name__ == "__main__":
    main()
