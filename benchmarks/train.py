"""Training throughput (stacked DTCNs through Lightning vs a plain loop), the sgemm bound, ensemble
step latency and the stack layouts of the train and tune stages.

    python benchmarks/train.py speed [--threads 2] [--windows-n 4096] [--epochs 2] [--batch 128]
    python benchmarks/train.py latency [--steps 1000] [--models DIR]
    python benchmarks/train.py stacks  --study DIR [--epochs 2] [--trials 48]

``speed`` (synthetic data, Table 2 size, window 10, the paper's Table 5 sizes for the six DOFs):
model-windows per second of the six DTCNs trained as one stacked network through the Lightning
Trainer, of one DTCN in a plain PyTorch loop (the reference) and of the six one after another;
the FLOPs of one window (forward + backward, counted) against the machine's sgemm rate measured in
the same run (the bound); one six-model ensemble step and a 200 s free run at 25 Hz, through the
NumPy engine and through the torch module (``DTCNPredictor(engine=False)``).

``latency``: only the ensemble step (one row and six) and the free run; ``--models DIR`` times
that folder's DBO-DTCN ensemble (e.g. the study's own tuned sizes) instead of random networks of
the Table 5 sizes.

``stacks`` (the study's training data: DIR holds conf/, data/denoised and models/): the wall time
of training a seed's two ensembles (untuned DTCN and DBO-DTCN, the tuned sizes of
``models/dbo-dtcn/s<seed>``) as one stack of 12 against one stack per ensemble, as the train stage
does now (a stack pads every GRU to its largest hidden size); and of ``--trials`` tuning trials
with hyperparameters drawn from ``tune.space`` (seeded), stacked ``tune.stack`` at a time in draw
order against in order of GRU size, as the tune stage does now. Same data and epochs in each pair.

Comparing two commits is the asv suite's job (``benchmarks/asv_bench``: ``asv continuous BASE
HEAD``, see benchmarks/README.md); the DTCN input, window and target experiments are
``experiments/dtcn_samples.py``. Timings on a shared machine are noisy: the ratio of two numbers
measured in the same run is what to read.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

SIZES = [(13, 3), (35, 10), (10, 2), (17, 24), (35, 14), (40, 3)]  # Table 5 (neurons, keys)
INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]


def table5_configs() -> list:
    """The six Table 5 DTCN sizes over the benchmark's 10 inputs and window of 10."""
    from auvid.models.dtcn import DTCNConfig

    return [DTCNConfig(n_inputs=10, window=10, neurons=h, keys=k) for h, k in SIZES]


def sgemm_gflops(seconds: float = 2.0) -> float:
    """Single-precision matrix-multiply rate of this machine (best of 2048^3 products)."""
    import torch

    a, b = torch.randn(2048, 2048), torch.randn(2048, 2048)
    a @ b
    best = np.inf
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t)
    return 2 * 2048 ** 3 / best / 1e9


def flops_per_window(cfg) -> float:
    """FLOPs of one window's forward and backward pass through one DTCN (counted by torch)."""
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    from auvid.models.dtcn import DTCN

    m = DTCN(cfg)
    x = torch.randn(64, cfg.window, cfg.n_inputs)
    with FlopCounterMode(display=False) as fc:
        m(x).sum().backward()
    return fc.get_total_flops() / 64


def synthetic(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    return (rng.normal(size=(n, 10, 10)).astype(np.float32),
            rng.normal(size=(n, 6)).astype(np.float32))


def stacked_rate(threads: int, n: int, epochs: int, batch: int) -> float:
    """Model-windows per second of the six Table 5 DTCNs trained as one stack through Lightning,
    after a short warm-up fit in the same process."""
    import lightning.pytorch as pl
    import torch

    from auvid.models.dtcn import DTCN
    from auvid.models.lightning import KeepBest, OneStepLoss, StackDataModule, StackModule

    torch.set_num_threads(threads)
    x, y = synthetic(n)
    cfgs = table5_configs()

    def fit(m: int, epochs: int) -> float:
        torch.manual_seed(0)
        module = StackModule([DTCN(c) for c in cfgs], [1e-3] * 6, [1e-4] * 6, OneStepLoss())
        dm = StackDataModule((x[:m], y[:m]), (x[:256], y[:256]), batch, 0)
        trainer = pl.Trainer(max_epochs=epochs, accelerator="auto", devices=1, logger=False,
                             enable_checkpointing=False, enable_progress_bar=False,
                             enable_model_summary=False, num_sanity_val_steps=0,
                             callbacks=[KeepBest(6, epochs)])
        start = time.perf_counter()
        trainer.fit(module, datamodule=dm)
        return time.perf_counter() - start

    fit(2 * batch, 1)  # a process's first steps (imports, compiled kernels, primitive caches)
    return 6 * n * epochs / fit(n, epochs)


def conv_ceiling(threads: int, batch: int, repeat: int = 20) -> float:
    """Model-windows per second if a training step were only the stack's TCN convolutions
    (forward and backward, the shapes of the six Table 5 DTCNs, window 10): what no change outside
    the convolutions can exceed."""
    import torch
    from torch.nn.functional import conv1d, pad

    from auvid.models.dtcn import DTCN
    from auvid.models.stack import DTCNBatch

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    net = DTCNBatch([DTCN(c) for c in table5_configs()])
    W, cfg, G = net.stacked(), net.cfg, 2 * net.M
    k, L, C = cfg.kernel_size, 10, G * cfg.filters
    x = torch.randn(batch, 10, L)
    hs = {d: torch.randn(batch, C, L + (k - 1) * d, requires_grad=True)
          for d in {2 ** b for b in range(cfg.blocks)}}

    def step():
        total = 0.0
        for b in range(cfg.blocks):
            d = 2 ** b
            for j in range(cfg.conv_layers):
                w = W[f"tcn{b}.{j}.w"]
                if b == 0 and j == 0:  # the shared input, one convolution per direction
                    total = total + sum(conv1d(pad(x, ((k - 1) * d, 0)), wi, dilation=d).sum()
                                        for wi in w.chunk(2))
                else:
                    total = total + conv1d(hs[d], w, dilation=d, groups=G).sum()
            if f"skip{b}.w" in W:
                total = total + sum(conv1d(x, wi).sum() for wi in W[f"skip{b}.w"].chunk(2))
        total.backward()

    for _ in range(3):
        step()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        step()
        times.append(time.perf_counter() - start)
    return 6 * batch / float(np.median(times))


def throughput(threads: int, n: int, epochs: int, batch: int) -> None:
    import torch

    from auvid.models.dtcn import DTCN, DTCNConfig

    torch.set_num_threads(threads)
    x, y = synthetic(n)
    cfgs = table5_configs()

    def plain_loop(cfg) -> float:
        torch.manual_seed(0)
        model = DTCN(cfg).train()
        opt = torch.optim.Adam(model.parameters(), lr=1e-3, weight_decay=1e-4)
        xt, yt = torch.as_tensor(x), torch.as_tensor(y[:, 0])
        start = time.perf_counter()
        for _ in range(epochs):
            for idx in torch.randperm(n).split(batch):
                opt.zero_grad()
                torch.nn.functional.mse_loss(model(xt[idx]), yt[idx]).backward()
                opt.step()
        return n * epochs / (time.perf_counter() - start)

    table2 = DTCNConfig(n_inputs=10, window=10, neurons=32, keys=16)  # the Table 2 size
    plain = plain_loop(table2)
    one_by_one = 6 / sum(1 / plain_loop(c) for c in cfgs)
    stacked = stacked_rate(threads, n, epochs, batch)
    ceiling = conv_ceiling(threads, batch)
    gflops = sgemm_gflops()
    fpw = flops_per_window(table2)
    bound = gflops * 1e9 / fpw
    print(f"training throughput ({threads} torch threads, window 10, batch {batch}, {n} windows x "
          f"{epochs} epochs, model-windows/s): six DTCNs stacked through Lightning {stacked:.0f}; "
          f"one DTCN in a plain loop {plain:.0f} (stacked/plain = {stacked / plain:.2f}); the six "
          f"one after another in plain loops {one_by_one:.0f} (stacked/that = "
          f"{stacked / one_by_one:.2f})")
    print(f"bound: sgemm {gflops:.0f} GFLOP/s / {fpw / 1e6:.2f} MFLOP per window (forward + "
          f"backward) = {bound:.0f} windows/s; stacked Lightning = {stacked / bound:.2f} of it")
    print(f"the stack's TCN convolutions alone (forward + backward, batch {batch}): "
          f"{ceiling:.0f} model-windows/s; stacked Lightning = {stacked / ceiling:.2f} of that")


def latency(threads: int, sim_seconds: float, steps: int, models_dir: str | None = None) -> None:
    """``models_dir``: time that folder's DBO-DTCN ensemble (first seed) instead of random
    networks of the Table 5 sizes; its outputs are scaled down like theirs (a timing, not a
    simulation of the vehicle)."""
    import torch

    from auvid.data.schema import STATE
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.dtcn import DTCN
    from auvid.models.ensemble import EnsemblePlant
    from auvid.models.features import Envelope, Scaler

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    if models_dir is not None:
        from auvid.models.ensemble import load_predictor

        models = load_predictor(models_dir, "dbo-dtcn")[0].models
        shapes = {(m.cfg.n_inputs, m.cfg.window) for m in models}
        if shapes != {(10, 10)}:
            raise SystemExit(f"--models {models_dir}: (inputs, window) {sorted(shapes)}; this "
                             "benchmark steps 10 inputs over a window of 10")
        print(f"{models_dir} dbo-dtcn: (neurons, keys) "
              f"{[(m.cfg.neurons, m.cfg.keys) for m in models]}")
    else:
        models = []
        for cfg in table5_configs():
            m = DTCN(cfg).eval()
            with torch.no_grad():
                m.head.weight.mul_(1e-3)  # keep the random models' increments small
                m.head.bias.zero_()
            models.append(m)
    scaler = Scaler(np.zeros(10), np.ones(10), np.zeros(6), np.full(6, 1e-3))
    env = Envelope(INPUTS, np.full(10, -1e9), np.full(10, 1e9), 0.0, np.full(10, -0.35),
                   np.full(10, 0.35))
    x1 = torch.zeros(1, 10, 10)
    with torch.inference_mode():
        for _ in range(5):
            [m(x1) for m in models]
        start = time.perf_counter()
        for _ in range(steps):
            [m(x1) for m in models]
        one_by_one = (time.perf_counter() - start) / steps
    print(f"the six DTCNs one by one ({threads} threads): {one_by_one * 1e3:.2f} ms per one-row "
          "forward (networks alone)")
    state = np.zeros(12)
    state[0] = 1.5
    n = int(round(sim_seconds / 0.04))
    finals = {}
    for label, kw in (("numpy engine", {}), ("torch module", {"engine": False})):
        start = time.perf_counter()
        predictor = DTCNPredictor("dtcn", models, list(STATE[:6]), scaler, "increment", **kw)
        predictor.network(np.zeros((1, 10, 10), np.float32))
        how = " (numba compiles the engine, or loads it from its cache)" if predictor.engine else ""
        print(f"[{label}] set-up and first forward{how}: {time.perf_counter() - start:.2f} s")
        plant = EnsemblePlant(predictor, INPUTS, 10, 0.04, env, list(STATE[:6]))
        plant.reset(state)
        for _ in range(5):
            plant.step(np.zeros(2))
        start = time.perf_counter()
        for _ in range(steps):
            plant.step(np.array([0.1, 0.0]))
        step = (time.perf_counter() - start) / steps
        plant.reset(state)
        start = time.perf_counter()
        for k in range(n):
            plant.step(np.array([0.1 * np.sign(np.sin(k / 100)), 0.0]))
        sim = time.perf_counter() - start
        finals[label] = plant.state
        plant6 = EnsemblePlant(predictor, INPUTS, 10, 0.04, env, list(STATE[:6]))
        plant6.reset(np.repeat(state[None], 6, axis=0))
        start = time.perf_counter()
        for _ in range(steps):
            plant6.step(np.zeros((6, 2)))
        step6 = (time.perf_counter() - start) / steps
        print(f"[{label}] ensemble step ({threads} threads): {step * 1e3:.2f} ms (target <= 0.6 "
              f"ms); batch of 6 rows: {step6 * 1e3:.2f} ms per step")
        print(f"[{label}] free-running simulation of {sim_seconds:.0f} s at 25 Hz ({n} steps): "
              f"{sim:.2f} s (target <= 3 s)")
    a, b = finals.values()
    print(f"final states of the two free runs: max |difference| {np.abs(a - b).max():.2e}")


def stacks(study: str, epochs: int, trials: int, seed: int = 1) -> None:
    import json
    from pathlib import Path

    import torch

    from auvid.config import compose
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.models.training import FitSettings, ModelSpec, fit, prepare
    from auvid.settings import from_section

    os.chdir(study)
    cfg = compose([])
    model = from_section(ModelSettings, cfg.model, "model")
    train = from_section(TrainSettings, cfg.train, "train")
    torch.set_num_threads(train.num_threads)
    data = prepare(cfg.paths.denoised, model, train)
    fs = FitSettings.from_train(train, seed, epochs=epochs)
    tuned = {d: json.loads((Path(cfg.paths.models) / "dbo-dtcn" / f"s{seed}" / d /
                            "model.json").read_text())["hparams"] for d in data.dofs}

    def wall(groups) -> float:
        start = time.perf_counter()
        for specs in groups:
            fit(specs, data, model, fs)
        return time.perf_counter() - start

    untuned = [ModelSpec(d, model.default_hparams(), seed) for d in data.dofs]
    dbo = [ModelSpec(d, tuned[d], seed) for d in data.dofs]
    one, per = wall([untuned + dbo]), wall([untuned, dbo])
    sizes = sorted(int(tuned[d]["neurons"]) for d in data.dofs)
    print(f"train, seed {seed}, {len(data.x_fit)} windows x {epochs} epochs (GRU sizes: untuned "
          f"{model.default_hparams()['neurons']}, tuned {sizes}): one stack of 12 {one:.1f} s; "
          f"one stack per ensemble {per:.1f} s (ratio {one / per:.2f})")
    import optuna

    from auvid.tuning.hpo import search_space

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    draw = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    space = search_space(cfg.tune.space)
    draws = [ModelSpec(data.dofs[i % len(data.dofs)],
                       model.default_hparams() | draw.ask(fixed_distributions=space).params, seed)
             for i in range(trials)]
    k = int(cfg.tune.stack)
    chunks = lambda specs: [specs[c:c + k] for c in range(0, len(specs), k)]  # noqa: E731
    drawn = wall(chunks(draws))
    ordered = wall(chunks(sorted(draws, key=lambda s: s.hparams["neurons"])))
    print(f"tune, {trials} trials drawn from tune.space, stacks of {k}, same data: in draw "
          f"order {drawn:.1f} s; in order of GRU size {ordered:.1f} s (ratio {drawn / ordered:.2f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", default="speed", choices=["speed", "latency", "stacks"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--windows-n", type=int, default=4096)
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--sim-seconds", type=float, default=200.0)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--study", default=".")
    ap.add_argument("--trials", type=int, default=48)
    ap.add_argument("--models", default=None,
                    help="latency: a trained models folder whose DBO-DTCN ensemble is timed")
    args = ap.parse_args()
    if args.what == "latency":
        latency(args.threads, args.sim_seconds, args.steps, args.models)
    elif args.what == "stacks":
        stacks(args.study, args.epochs, args.trials)
    else:
        throughput(args.threads, args.windows_n, args.epochs, args.batch)
        latency(args.threads, args.sim_seconds, args.steps)


if __name__ == "__main__":
    main()
