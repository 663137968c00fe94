"""One small module per stage: read the composed config, call the library, write artifacts, log to MLflow.

Each module exposes ``run(cfg, *subcommands)``. These are the only modules that read configs and write
outputs; the library folders (vehicle, data, denoise, ...) work on arrays and dataclasses.
"""
