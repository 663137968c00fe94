"""Does a longer truncation help the grey box? Retrains the study's ``hybrid`` with one
truncation length at a time (``train.hybrid.horizons`` = [H]) for each seed, on the study's
training data and backbone as its train stage builds them (params.yaml), and sails the
validation tests free with it. Prints, per horizon: its length in seconds, the residuals each
seed's fit kept and the pooled tails error its fit scored (what the train stage compares
between horizons); then the median free-running RMSE over seeds per (test, DOF) that moves, with
the residuals the fit kept and with every residual on, beside the study's own ``mechanistic``
and ``hybrid`` rows of ``reports/tables/table6_accuracy.csv``; against the truth where the
study has it (else the denoised record).

    python experiments/hybrid_horizons.py --study DIR --horizons 100 800 --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np


def main() -> None:
    import pandas as pd
    import torch

    from auvid.evaluation import accuracy
    from auvid.models.hybrid import fit_hybrid, refine_backbone
    from auvid.models.identify import least_squares_backbone
    from auvid.models.training import FitSettings
    from auvid.reporting.document import markdown_table
    from hybrid_ablation import training_data, validation_data, with_table6

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=Path("."), help="a study folder (models/)")
    ap.add_argument("--horizons", type=int, nargs="+", default=[100, 800],
                    help="truncation lengths, in steps, each fitted on its own")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--truth", type=Path, default=None,
                    help="the truth dataset (default: STUDY/data/truth where it matches)")
    args = ap.parse_args()
    meta, source, tables, reference, ref = validation_data(args.study, args.truth)

    torch.set_num_threads(2)
    data, train, physics, model = training_data(args.study, meta)
    backbone = refine_backbone(data, least_squares_backbone(data, train, physics),
                               train.hybrid.refine, train.hybrid.stride).backbone
    predictors, fits = {}, []
    for h in args.horizons:
        settings = dataclasses.replace(train.hybrid, horizons=[h])
        for seed in args.seeds:
            t0 = time.perf_counter()
            fitted = fit_hybrid(data, backbone, model, FitSettings.from_train(train, seed),
                                settings, seed)
            p = fitted.predictor
            fits.append({"horizon": h, "seconds": round(h * data.dt, 1), "seed": seed,
                         "kept": ",".join(d for d, a in zip(p.dofs, p.active, strict=True) if a)
                         or "none",
                         "tails_mse": fitted.tail_scores[h],
                         "fit_s": round(time.perf_counter() - t0)})
            print(fits[-1], flush=True)
            predictors[(f"h{h} kept", seed)] = (p, data.envelope)
            predictors[(f"h{h} every", seed)] = (
                dataclasses.replace(p, active=np.ones(len(p.dofs), bool)), data.envelope)
    print("\nEach fit: the residuals kept and its tails error\n")
    print("\n".join(markdown_table(pd.DataFrame(fits), digits=4)))
    preds = accuracy.predict_all(predictors, meta, tables, ["free-running"])
    acc = accuracy.accuracy_table(preds, ref, meta["dofs"], meta["window"], reference)
    acc = acc[(acc["mode"] == "free-running") & acc.moves]
    med = acc.groupby(["method", "test", "dof"]).rmse.median().unstack(0)
    med = med[[f"h{h} {v}" for h in args.horizons for v in ("kept", "every")]]
    med = with_table6(med, args.study, reference, ["mechanistic", "hybrid"])
    print(f"\nMedian free-running RMSE over seeds {args.seeds} against the {reference}, "
          f"validation tests of {source}\n")
    print("\n".join(markdown_table(med.reset_index(), digits=4)))
    complete = acc.groupby("method").complete.all()
    print("\nEvery free run complete:", bool(complete.all()),
          "" if complete.all() else f"(not: {list(complete[~complete].index)})")


if __name__ == "__main__":
    main()
