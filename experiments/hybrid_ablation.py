"""What does each residual network add to the grey box's free run? Every seed's trained
``hybrid`` sails the validation tests again with its residuals switched per DOF: none (the
refined backbone alone), the ones its fit kept (the model of Table 6), every one, and each DOF's
alone; beside them the least-squares backbone before its refinement (``ls``, fitted again from
the study's params.yaml as the train stage fits it). Prints the median free-running RMSE and R2
over seeds per (test, DOF) that moves, the RMSE beside the study's DBO-DTCN and mechanistic rows
of ``reports/tables/table6_accuracy.csv``, against the truth where the study has it (else the
denoised record). Then what the fit's residual selection saw: on each training test's
early-stopping tail, each DOF's free-running error with only its own residual on, relative to
the backbone alone's (median over seeds), with its mean over the tests per seed (the fit's
``auvid.models.hybrid.select_residuals`` averages the same ratios over the tests, but starts
with every residual on, so the others' effect enters too).

    python experiments/hybrid_ablation.py --study DIR
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np


def main() -> None:
    import pandas as pd

    from auvid.evaluation import accuracy
    from auvid.models.ensemble import load_predictor, method_seeds, scaling_of
    from auvid.reporting.document import markdown_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=Path("."), help="a study folder (models/)")
    ap.add_argument("--truth", type=Path, default=None,
                    help="the truth dataset (default: STUDY/data/truth where it matches)")
    ap.add_argument("--compare", nargs="*", default=["dbo-dtcn", "mechanistic"],
                    help="Table 6 rows printed beside the variants")
    args = ap.parse_args()
    models = args.study / "models"
    meta, source, tables, reference, ref = validation_data(args.study, args.truth)
    if "hybrid" not in meta["methods"]:
        raise SystemExit(f"{models}/manifest.json: no hybrid was trained (train.peers)")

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
    med = with_table6(med, args.study, reference, args.compare)
    print(f"Median free-running RMSE over seeds {method_seeds(meta, 'hybrid')} against the "
          f"{reference}, validation tests of {source}; hybrid residuals per variant\n")
    print("\n".join(markdown_table(med.reset_index(), digits=3)))
    r2 = acc.groupby(["method", "test", "dof"]).r2.median().unstack(0)[order]
    print("\nMedian free-running R2 over seeds\n")
    print("\n".join(markdown_table(r2.reset_index(), digits=3)))
    data = training_data(args.study, meta)[0]
    ratios = pd.concat([tails_ratios(data, load_predictor(models, "hybrid", seed)[0], seed)
                        for seed in method_seeds(meta, "hybrid")])
    per_test = ratios.groupby(["test", "dof"]).ratio.median().unstack("dof")[fitted.dofs]
    print("\nTraining tests' tails: each DOF's error with its own residual alone, relative to "
          "the backbone alone's (median over seeds)\n")
    print("\n".join(markdown_table(per_test.reset_index(), digits=3)))
    mean = ratios.groupby(["seed", "dof"]).ratio.mean().unstack("dof")[fitted.dofs]
    print("\nThe same, averaged over the training tests, per seed\n")
    print("\n".join(markdown_table(mean.reset_index(), digits=3)))


def tails_ratios(data, fitted, seed):
    """One row per (training test, DOF): the DOF's free-running error on the test's
    early-stopping tail with only its own residual on, relative to the backbone alone's."""
    import pandas as pd

    from auvid.models.hybrid import Tails, TorchBackbone, residual_data

    res = residual_data(data, fitted.backbone)[0]
    res = dataclasses.replace(res, scaler=fitted.residual.scaler, _segments={})
    tails = Tails(res, TorchBackbone(fitted.backbone, res.dofs, res.inputs, res.scaler))
    alone = tails.per_test()
    rows = []
    for j, dof in enumerate(res.dofs):
        own = tails.per_test(fitted.residual.stacked, np.eye(len(res.dofs), dtype=bool)[j])
        rows += [{"seed": seed, "test": name, "dof": dof, "ratio": own[i, j] / alone[i, j]}
                 for i, name in enumerate(res.tables)]
    return pd.DataFrame(rows)


def validation_data(study: Path, truth: Path | None = None):
    """The study's manifest, its dataset folder, the validation tests' tables, and what they are
    scored against: ("truth", the truth's tables) where ``truth`` (default STUDY/data/truth)
    matches them, else ("denoised", the tables themselves)."""
    from auvid.data.schema import read_dataset
    from auvid.evaluation.run import validation_truth
    from auvid.models.ensemble import read_manifest

    meta = read_manifest(study / "models")
    source = Path(meta["source"])
    source = source if source.is_absolute() else study / source
    tables = read_dataset(source, split="validation")[1]
    found = validation_truth(truth or study / "data" / "truth", tables)
    reference, ref = ("denoised", tables) if found is None else ("truth", found)
    return meta, source, tables, reference, ref


def with_table6(med, study: Path, reference: str, methods):
    """``med`` (rows (test, DOF)) joined with the median free-running RMSE over seeds of the
    study's Table 6 rows ``methods`` against ``reference`` (unchanged where there are none)."""
    import pandas as pd

    t6 = study / "reports" / "tables" / "table6_accuracy.csv"
    if not t6.is_file() or not methods:
        return med
    rows = pd.read_csv(t6)
    rows = rows[(rows.reference == reference) & (rows["mode"] == "free-running")
                & rows.method.isin(methods)]
    if not len(rows):
        return med
    return med.join(rows.groupby(["test", "dof", "method"]).rmse.median().unstack("method"))


def training_data(study: Path, meta: dict):
    """The train stage's training data of the study (``prepare`` from its params.yaml), its
    train settings, its vehicle's physics and its model settings."""
    import os

    from auvid.config import load_params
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
        return prepare(Path(meta["source"]), model, train), train, _physics(cfg), model
    finally:
        os.chdir(cwd)


def least_squares(study: Path, meta: dict):
    """The hybrid's least-squares backbone before its refinement, fitted as the train stage fits
    it from the study's params.yaml and training data."""
    from auvid.models.identify import least_squares_backbone

    return least_squares_backbone(*training_data(study, meta)[:3])


if __name__ == "__main__":
    main()
