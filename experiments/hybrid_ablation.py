"""What does each residual network add to the grey box's free run? Every seed's trained
``hybrid`` sails the validation tests again with its residuals switched per DOF: none (the
refined backbone alone), the ones its fit kept (the model of Table 6), every one, and each DOF's
alone; beside them the least-squares backbone before its refinement (``ls``, fitted again from
the study's params.yaml as the train stage fits it). Prints the median free-running RMSE and R2 over seeds per (test, DOF) that moves,
the RMSE beside the study's DBO-DTCN and mechanistic rows of
``reports/tables/table6_accuracy.csv``, against the truth where the study has it (else the
denoised record).

    python experiments/hybrid_ablation.py --study DIR
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np


def main() -> None:
    import pandas as pd

    from auvid.data.schema import read_dataset
    from auvid.evaluation import accuracy
    from auvid.evaluation.run import validation_truth
    from auvid.models.ensemble import load_predictor, method_seeds, read_manifest, scaling_of
    from auvid.reporting.document import markdown_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=Path("."), help="a study folder (models/)")
    ap.add_argument("--truth", type=Path, default=None,
                    help="the truth dataset (default: STUDY/data/truth where it matches)")
    ap.add_argument("--compare", nargs="*", default=["dbo-dtcn", "mechanistic"],
                    help="Table 6 rows printed beside the variants")
    args = ap.parse_args()
    models = args.study / "models"
    meta = read_manifest(models)
    if "hybrid" not in meta["methods"]:
        raise SystemExit(f"{models}/manifest.json: no hybrid was trained (train.peers)")
    source = Path(meta["source"])
    source = source if source.is_absolute() else args.study / source
    tables = read_dataset(source, split="validation")[1]
    truth = validation_truth(args.truth or args.study / "data" / "truth", tables)
    reference, ref = ("denoised", tables) if truth is None else ("truth", truth)

    import torch

    torch.set_num_threads(1)  # batches of a few runs: a second thread only thrashes
    envelope = scaling_of(meta, "hybrid")[1]
    predictors = {}
    for seed in method_seeds(meta, "hybrid"):
        fitted = load_predictor(models, "hybrid", seed)[0]
        D = len(fitted.dofs)
        masks = {"backbone": np.zeros(D, bool), "kept": np.asarray(fitted.active, bool),
                 "every": np.ones(D, bool)}
        masks |= {f"+{d}": np.eye(D, dtype=bool)[j] for j, d in enumerate(fitted.dofs)}
        for name, mask in masks.items():
            predictors[(name, seed)] = (dataclasses.replace(fitted, active=mask), envelope)
    predictors[("ls", None)] = (least_squares(args.study, meta), envelope)
    preds = accuracy.predict_all(predictors, meta, tables, ["free-running"])
    acc = accuracy.accuracy_table(preds, ref, meta["dofs"], meta["window"], reference)
    acc = acc[(acc["mode"] == "free-running") & acc.moves]
    med = acc.groupby(["method", "test", "dof"]).rmse.median().unstack(0)
    order = ["ls", "backbone", "kept", "every"] + [f"+{d}" for d in fitted.dofs]
    med = med[order]
    t6 = args.study / "reports" / "tables" / "table6_accuracy.csv"
    if t6.is_file() and args.compare:
        rows = pd.read_csv(t6)
        rows = rows[(rows.reference == reference) & (rows["mode"] == "free-running")
                    & rows.method.isin(args.compare)]
        if len(rows):
            med = med.join(rows.groupby(["test", "dof", "method"]).rmse.median()
                           .unstack("method"))
    print(f"Median free-running RMSE over seeds {method_seeds(meta, 'hybrid')} against the "
          f"{reference}, validation tests of {source}; hybrid residuals per variant\n")
    print("\n".join(markdown_table(med.reset_index(), digits=3)))
    r2 = acc.groupby(["method", "test", "dof"]).r2.median().unstack(0)[order]
    print("\nMedian free-running R2 over seeds\n")
    print("\n".join(markdown_table(r2.reset_index(), digits=3)))


def least_squares(study: Path, meta: dict):
    """The hybrid's least-squares backbone before its refinement, fitted as the train stage fits
    it from the study's params.yaml and training data."""
    import os

    from auvid.config import load_params
    from auvid.models.identify import least_squares_backbone
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.models.training import prepare
    from auvid.settings import from_section
    from auvid.stages.train import _physics

    cfg = load_params(study / "params.yaml")
    cwd = os.getcwd()
    os.chdir(study)  # the params' paths are the study's
    try:
        model = from_section(ModelSettings, cfg.model, "model")
        train = from_section(TrainSettings, cfg.train, "train")
        data = prepare(Path(meta["source"]), model, train)
        return least_squares_backbone(data, train, _physics(cfg))
    finally:
        os.chdir(cwd)


if __name__ == "__main__":
    main()
