"""Tuning the DTCN hyperparameters: Optuna studies run in rounds, the DBO sampler, the
sampler comparison (README.md beside this file)."""
