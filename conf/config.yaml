# The study's configuration, composed by Hydra. `auvid <stage> key=value` composes it on the fly;
# `auvid compose` writes it to params.yaml, which dvc.yaml's stages read (`--params params.yaml`).
# Each stage has its own group; a study profile (conf/study/) swaps in that stage's budget option.
defaults:
  - _self_
  - vehicle: remus100
  - maneuvers: default
  - simulate: default
  - importer: default
  - denoise: default
  - model: dtcn
  - train: default
  - tune: default
  - benchmark: default
  - evaluate: default
  - plan: default
  - follow: default
  - report: default
  - tracking: local
  - study: default

study_name: auvid
seed: 0

# What a stage says while it runs (auvid.progress); no result depends on it, nor any dvc.yaml stage.
# `auvid <stage> --quiet` / `--verbose` and $AUVID_VERBOSITY override the verbosity.
progress:
  verbosity: normal   # quiet | normal | verbose (a line per model, study or run as it finishes)
  interval_s: 30      # without a terminal: a plain progress line at least this often
  every_pct: 5        # ... and each time another this many percent are done
  terminal: auto      # auto (bars when standard error is a terminal) | always | never

# Where every stage reads and writes; relative to the repository root.
paths:
  raw: data/raw                # the dataset the later stages read (simulated noisy tests, or imported logs)
  truth: data/truth            # clean reference of simulated data (truth-based scores only)
  denoised: data/denoised
  tuned: data/tuned            # the tuned hyperparameters (hyperparameters.json), from tune-collect
  models: models
  route: data/route            # the planned route: waypoints.csv, route.json
  following: reports/following # the path-following time series, one Parquet table per run
  studies: studies             # the Optuna storage
  report: reports              # study.md and study.html
  tables: reports/tables
  figures: reports/figures
  metrics: reports/metrics
