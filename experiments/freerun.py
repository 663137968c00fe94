"""Free-running accuracy of DTCN training variants, over seeds: which training simulates best.

    python experiments/freerun.py [--study DIR] [--seeds 0 1 2] [--variants one-step dof ensemble]
                                  [--simulate-dofs DOF ...] [--split validation|train]
                                  [--tests NAME ...] [--bagged]

In the study folder DIR (conf/ and data/denoised, data/truth; default: the current folder) it
trains the six DTCNs per seed with the profile's settings and the untuned hyperparameters (one
shared one-step phase per seed), applies each variant's simulation training (``dof``: each DOF
fed back its own predictions; ``ensemble``: the six fed back together; ``*-long``: the same with
100-step rollouts; ``ensemble-250``: 250-step (10 s) rollouts for 6 epochs; ``one-step``: none;
``mirror``: one-step training on the tests plus their port/starboard mirror images;
``select-rollout``: one-step training of its own, each model keeping the epoch whose 100-step
early-stopping rollouts (``train.select``) are best, ``select-rollout-25`` the same with 25
steps), and prints
the free-running R2 of the validation manoeuvres against the clean truth (and the denoised data)
per variant: median over the seeds [min, max], with the runs the plant stopped counted.
``--simulate-dofs v r`` keeps the simulation training of those DOFs' models only (the others
keep their one-step weights). ``--split train`` free-runs the training tests instead (how well
the models simulate the very tests they were fitted to), ``--tests`` keeps only the named tests
of the split. Overrides after ``--`` go to the composed config (e.g. ``-- train.epochs=10``).
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from dataclasses import replace

import numpy as np

WANT = {"hzz": ("u", "v", "r"), "turning": ("u", "v", "r"), "vzz": ("w", "q")}
# simulation-training variants: overrides of train.simulation
SIMULATION = {"dof": {"mode": "dof"}, "ensemble": {"mode": "ensemble"},
              "ensemble-long": {"mode": "ensemble", "horizon": 100, "horizon_start": 10,
                                "stride": 40, "batch_size": 32},
              "ensemble-250": {"mode": "ensemble", "horizon": 250, "horizon_start": 25,
                               "stride": 50, "batch_size": 16, "epochs": 6},
              "dof-long": {"mode": "dof", "horizon": 100, "horizon_start": 10, "stride": 40,
                           "batch_size": 32}}
# epoch-selection variants: overrides of train.select (one-step training, the kept epoch chosen by
# the early-stopping rollouts of each DOF's model)
SELECT = {"select-rollout": {"kind": "rollout"},
          "select-rollout-25": {"kind": "rollout", "horizon": 25}}


class Bagged:
    """The mean of several predictors' next-state predictions (model averaging over seeds)."""

    def __init__(self, predictors):
        self.predictors = predictors

    def predict(self, x, state, rudders):
        return np.mean([p.predict(x, state, rudders) for p in self.predictors], axis=0)


def free_running_r2(models, data, truth: dict, tables: dict, manifest) -> dict:
    """{(reference, test, dof): r2} and {test: stopped?} of one six-DTCN ensemble (or of the
    average of several: ``models`` a list of model lists)."""
    from auvid.evaluation import accuracy
    from auvid.models.baselines import DTCNPredictor

    if models and isinstance(models[0], list):
        pred = Bagged([DTCNPredictor("dtcn", m, data.dofs, data.scaler, data.target)
                       for m in models])
    else:
        pred = DTCNPredictor("dtcn", models, data.dofs, data.scaler, data.target)
    meta = {"inputs": data.inputs, "dofs": data.dofs, "window": data.window, "dt": data.dt}
    preds = accuracy.predict_all({("v", 0): (pred, data.envelope)}, meta, tables, ["free-running"])
    out, stopped = {}, {}
    for ref, tabs in (("truth", truth), ("denoised", tables)):
        acc = accuracy.accuracy_table(preds, tabs, data.dofs, data.window, ref)
        for _, r in acc.iterrows():
            out[(ref, r["test"], r["dof"])] = r["r2"] if r["complete"] else -np.inf
            stopped[r["test"]] = not r["complete"]
    osa = accuracy.overshoot_table(preds, tables, manifest, "denoised", truth)
    first = {r["test"]: r["first_osa_error_pct"] for _, r in osa[osa.method == "v"].iterrows()}
    return {"r2": out, "stopped": stopped, "osa": first}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=".")
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=["one-step", "dof", "ensemble"])
    ap.add_argument("--split", default="validation", choices=["validation", "train"],
                    help="the tests to free-run (train: the tests the models were fitted to)")
    ap.add_argument("--tests", nargs="+", default=None, help="only these tests of the split")
    ap.add_argument("--simulate-dofs", nargs="+", default=None,
                    help="keep the simulation training of these DOFs' models only; the others "
                         "keep their one-step weights")
    ap.add_argument("--bagged", action="store_true",
                    help="also the average of each variant's seeds (model averaging)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    import torch

    from auvid.config import compose
    from auvid.data.schema import read_dataset
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.models.training import (
        FitSettings,
        ModelSpec,
        fit_one_step,
        fit_simulation,
        prepare,
    )
    from auvid.settings import from_section

    os.chdir(args.study)
    cfg = compose(args.overrides)
    model = from_section(ModelSettings, cfg.model, "model")
    train = from_section(TrainSettings, cfg.train, "train")
    torch.set_num_threads(train.num_threads)
    manifest, tables = read_dataset(cfg.paths.denoised, split=args.split)
    truth = read_dataset(cfg.paths.truth, split=args.split)[1]
    if args.tests:
        unknown = sorted(set(args.tests) - set(tables))
        if unknown:
            raise SystemExit(f"--tests: {unknown} are not {args.split} tests of "
                             f"{cfg.paths.denoised} ({sorted(tables)})")
        tables = {n: tables[n] for n in args.tests}
        truth = {n: truth[n] for n in args.tests}
    rows: dict[str, list] = {v: [] for v in args.variants}
    datas = {False: prepare(cfg.paths.denoised, model, train)}
    unknown = sorted(set(args.simulate_dofs or ()) - set(datas[False].dofs))
    if unknown:
        raise SystemExit(f"--simulate-dofs: {unknown} are not modelled DOFs {datas[False].dofs}")
    if "mirror" in args.variants:
        datas[True] = prepare(cfg.paths.denoised, model, train, mirror=True)
    kept: dict[str, list] = {}
    shared = any(v not in SELECT for v in args.variants)  # a SELECT variant trains its own
    for seed in args.seeds:
        fs = FitSettings.from_train(train, seed)
        untuned = {m: [ModelSpec(d, model.default_hparams(), seed) for d in data.dofs]
                   for m, data in datas.items()}
        base = {}
        for mirror, data in datas.items() if shared else ():
            start = time.perf_counter()
            base[mirror] = (fit_one_step(untuned[mirror], data, model, fs),
                            time.perf_counter() - start)
        for v in args.variants:
            mirror = v == "mirror"
            start = time.perf_counter()
            if v in SELECT:
                stack, wall = fit_one_step(untuned[False], datas[False], model, replace(
                    fs, select=replace(train.select, **SELECT[v]))), 0.0
            else:
                stack, wall = base[mirror]
                stack = copy.deepcopy(stack)
            if v in SIMULATION:
                mode = replace(train.simulation, **SIMULATION[v])
                # the members that keep their one-step weights (--simulate-dofs)
                before = {i: stack.net.member_state(i) for i, spec in enumerate(stack.specs)
                          if args.simulate_dofs and spec.dof not in args.simulate_dofs}
                fit_simulation(stack, datas[mirror], mode, fs)
                for i, state in before.items():
                    stack.net.load_member_state(i, state)
            models = [r.model for r in stack.finish()]
            kept.setdefault(v, []).append(models)
            res = free_running_r2(models, datas[mirror], truth, tables, manifest)
            res["wall_s"] = wall + time.perf_counter() - start
            rows[v].append(res)
            print(f"seed {seed} {v:9s}: " + "  ".join(
                f"{t}.{d} {res['r2'][('truth', t, d)]:.3f}" for t in tables for d in
                WANT[manifest.test(t).kind]) + f"  ({res['wall_s']:.0f} s)", flush=True)
    if args.bagged:  # each variant's seeds averaged into one model
        for v in list(rows):
            res = free_running_r2(kept[v], datas[v == "mirror"], truth, tables, manifest)
            res["wall_s"] = 0.0
            rows[f"{v} bagged"] = [res]
    print(f"\nfree-running R2 against the truth, median over seeds {args.seeds} [min, max]; "
          "a stopped run counts as -inf; first overshoot error vs data in %")
    for v, rs in rows.items():
        cells = []
        for t in tables:
            for d in WANT[manifest.test(t).kind]:
                vals = [r["r2"][("truth", t, d)] for r in rs]
                cells.append(f"{t}.{d} {np.median(vals):.3f} [{min(vals):.2f}, {max(vals):.2f}]")
        osa = {t: np.median([r["osa"].get(t, np.nan) for r in rs]) for t in rs[0]["osa"]}
        stopped = sum(sum(r["stopped"].values()) for r in rs)
        print(f"{v:9s} " + "  ".join(cells) + f"  first OSA {osa}  stopped runs {stopped}  "
              f"wall {np.median([r['wall_s'] for r in rs]):.0f} s/seed")


if __name__ == "__main__":
    main()
