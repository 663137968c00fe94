"""Training throughput (Lightning vs a plain loop), ensemble step latency, and the input/window/target
experiments of the DTCN samples.

    python benchmarks/train.py                  # throughput + latency (synthetic data, Table 2 size)
    python benchmarks/train.py inputs  --study DIR [--dofs w q] [--epochs 6]
    python benchmarks/train.py window  --study DIR [--windows 5 10 20]
    python benchmarks/train.py target  --study DIR

The experiments train one DTCN per variant and DOF on the study's training tests (DIR holds conf/
and data/denoised) and print the early-stopping RMSE. Timings on a shared machine are noisy: the
ratio of two numbers measured in the same run is what to read.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def throughput(threads: int, n: int, epochs: int, batch: int) -> None:
    import lightning.pytorch as pl
    import torch

    from auvid.models.dtcn import DTCNConfig
    from auvid.models.lightning import DofDataModule, DTCNModule

    torch.set_num_threads(threads)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(n, 10, 10)).astype(np.float32)
    y = rng.normal(size=n).astype(np.float32)
    cfg = DTCNConfig(n_inputs=10, window=10, neurons=32, keys=16)  # Table 2 sizes
    # plain loop
    pl.seed_everything(0, verbose=False)
    module = DTCNModule(cfg, 1e-3, 1e-4)
    opt = module.configure_optimizers()
    dm = DofDataModule(x, y, x[:256], y[:256], batch_size=batch)
    module.train()
    start = time.perf_counter()
    for _ in range(epochs):
        for xb, yb in dm.train_dataloader():
            opt.zero_grad()
            loss = torch.nn.functional.mse_loss(module.model(xb), yb)
            loss.backward()
            opt.step()
    plain = n * epochs / (time.perf_counter() - start)
    # Lightning Trainer, same model, data and epochs (no logger/checkpoint/progress bar, no val)
    pl.seed_everything(0, verbose=False)
    module = DTCNModule(cfg, 1e-3, 1e-4)
    trainer = pl.Trainer(max_epochs=epochs, accelerator="cpu", logger=False,
                         enable_checkpointing=False, enable_progress_bar=False,
                         enable_model_summary=False, limit_val_batches=0, num_sanity_val_steps=0)
    start = time.perf_counter()
    trainer.fit(module, train_dataloaders=dm.train_dataloader())
    light = n * epochs / (time.perf_counter() - start)
    print(f"training throughput ({threads} torch threads, window 10, batch {batch}, {n} windows x "
          f"{epochs} epochs): plain loop {plain:.0f} windows/s, Lightning {light:.0f} windows/s, "
          f"Lightning/plain = {light / plain:.3f} (target >= 0.90)")


def latency(threads: int, sim_seconds: float, steps: int) -> None:
    import torch

    from auvid.data.schema import STATE
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.dtcn import DTCN, DTCNConfig
    from auvid.models.ensemble import EnsemblePlant
    from auvid.models.features import Envelope, Scaler

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    inputs = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]
    # the paper's Table 5 sizes (neurons, keys) per DOF u, v, w, p, q, r
    sizes = [(13, 3), (35, 10), (10, 2), (17, 24), (35, 14), (40, 3)]
    models = []
    for neurons, keys in sizes:
        m = DTCN(DTCNConfig(10, 10, neurons=neurons, keys=keys)).eval()
        with torch.no_grad():
            m.head.weight.mul_(1e-3)  # keep the random models' increments small
            m.head.bias.zero_()
        models.append(m)
    scaler = Scaler(np.zeros(10), np.ones(10), np.zeros(6), np.full(6, 1e-3))
    env = Envelope(inputs, np.full(10, -1e9), np.full(10, 1e9), 0.0, np.full(10, -0.35),
                   np.full(10, 0.35))
    plant = EnsemblePlant(DTCNPredictor("dtcn", models, list(STATE[:6]), scaler, "increment"),
                          inputs, 10, 0.04, env, list(STATE[:6]))
    x1 = torch.zeros(1, 10, 10)
    with torch.inference_mode():
        for _ in range(5):
            [m(x1) for m in models]
        start = time.perf_counter()
        for _ in range(steps):
            [m(x1) for m in models]
        one_by_one = (time.perf_counter() - start) / steps
        stacked = plant.predictor.stacked
        net = {}
        for label, max_batch in (("conv1d", 0), ("batched matmul", 10 ** 9)):
            stacked.batched_convs_max_batch = max_batch
            start = time.perf_counter()
            for _ in range(steps):
                stacked(x1)
            net[label] = (time.perf_counter() - start) / steps
        stacked.batched_convs_max_batch = type(stacked).batched_convs_max_batch
    state = np.zeros(12)
    state[0] = 1.5
    plant.reset(state)
    for _ in range(5):
        plant.step(np.zeros(2))
    start = time.perf_counter()
    for _ in range(steps):
        plant.step(np.array([0.1, 0.0]))
    step = (time.perf_counter() - start) / steps
    n = int(round(sim_seconds / 0.04))
    plant.reset(state)
    start = time.perf_counter()
    for k in range(n):
        plant.step(np.array([0.1 * np.sign(np.sin(k / 100)), 0.0]))
    sim = time.perf_counter() - start
    plant6 = EnsemblePlant(plant.predictor, inputs, 10, 0.04, env, list(STATE[:6]))
    plant6.reset(np.repeat(state[None], 6, axis=0))
    start = time.perf_counter()
    for _ in range(steps):
        plant6.step(np.zeros((6, 2)))
    step6 = (time.perf_counter() - start) / steps
    print(f"ensemble step ({threads} threads): {step * 1e3:.2f} ms (target < 2 ms); the six DTCNs "
          f"one by one: {one_by_one * 1e3:.2f} ms for the networks alone "
          f"(stacked/one-by-one = {step / one_by_one:.2f}); batch of 6 plants: "
          f"{step6 * 1e3:.2f} ms per step")
    print(f"stacked network alone, batch 1: TCN as conv1d {net['conv1d'] * 1e3:.2f} ms, as batched "
          f"matmul {net['batched matmul'] * 1e3:.2f} ms (ratio "
          f"{net['batched matmul'] / net['conv1d']:.2f})")
    print(f"free-running simulation of {sim_seconds:.0f} s at 25 Hz ({n} steps): {sim:.2f} s "
          f"(target < 10 s)")


def experiment(kind: str, study: str, dofs: list[str], epochs: int, windows: list[int]) -> None:
    import torch

    from auvid.config import compose
    from auvid.models.training import default_hparams, fit_dof, prepare_dof_data

    torch.set_num_threads(1)
    os.chdir(study)
    if kind == "inputs":
        variants = {
            "6 nu + 2 rudders (8)": ["u", "v", "w", "p", "q", "r", "delta1", "delta2"],
            "6 nu + theta + 2 rudders (9)": ["u", "v", "w", "p", "q", "r", "theta", "delta1",
                                             "delta2"],
            "6 nu + phi, theta + 2 rudders (10)": ["u", "v", "w", "p", "q", "r", "phi", "theta",
                                                   "delta1", "delta2"],
        }
        overrides = {k: [f"model.inputs=[{','.join(v)}]"] for k, v in variants.items()}
    elif kind == "window":
        overrides = {f"window {w}": [f"model.window={w}"] for w in windows}
    else:
        overrides = {"target increment": ["model.target=increment"],
                     "target next": ["model.target=next"]}
    print(f"{kind} experiment: early-stopping RMSE (physical units), {epochs} epochs, seed 0")
    for label, ov in overrides.items():
        cfg = compose([*ov, f"train.max_epochs={epochs}"])
        row = []
        for d in dofs:
            data = prepare_dof_data(cfg, d)
            start = time.perf_counter()
            res = fit_dof(cfg, d, default_hparams(cfg), data)
            row.append(f"{d}: {res.val_rmse:.3e} ({time.perf_counter() - start:.0f} s)")
        print(f"  {label:36s} " + "  ".join(row), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", default="speed", choices=["speed", "inputs", "window",
                                                                  "target"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--windows-n", type=int, default=2048)
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--sim-seconds", type=float, default=200.0)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--study", default=".")
    ap.add_argument("--dofs", nargs="+", default=["w", "q"])
    ap.add_argument("--windows", nargs="+", type=int, default=[5, 10, 20])
    args = ap.parse_args()
    if args.what == "speed":
        throughput(args.threads, args.windows_n, args.epochs, args.batch)
        latency(args.threads, args.sim_seconds, args.steps)
    else:
        experiment(args.what, args.study, args.dofs, args.epochs, args.windows)


if __name__ == "__main__":
    main()
