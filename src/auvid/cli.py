"""``auvid <stage> [hydra overrides]`` - one console entry for every stage of the study.

Kept import-light: the stage table below is plain data, and a stage's module (with torch, mlflow,
dvc behind it) is imported only when that stage runs, so ``auvid --help`` answers at once.
"""

from __future__ import annotations

import sys

# stage name -> (module under auvid.stages, one-line help)
STAGES: dict[str, tuple[str, str]] = {
    "simulate": ("simulate", "simulate the manoeuvring tests -> data/raw (noisy), data/truth (clean)"),
    "import": ("import_logs", "import your own CSV/Parquet test logs -> data/imported"),
    "denoise": ("denoise", "wavelet denoising, basis/level sweep (Table 1) -> data/denoised"),
    "tune": ("tune", "tune the per-DOF DTCN hyperparameters with an Optuna sampler (Table 5); "
             "`auvid tune worker` joins a running study"),
    "benchmark-samplers": ("benchmark_samplers", "DBO vs other optimisers on F1-F6 (Figure 9)"),
    "train": ("train", "train the six per-DOF DTCN models and the baselines -> models/"),
    "evaluate": ("evaluate", "one-step and free-running accuracy, overshoot angles (Tables 6-7)"),
    "plan": ("plan", "3D A*/Theta*/Lazy Theta* route planning in a voxel sea model (Tables 8-9)"),
    "follow": ("follow", "3D LOS + PID path following of the route through currents"),
    "report": ("report", "write reports/study.md (+ HTML) from the artifacts"),
    "compose": ("compose", "compose conf/ with overrides into params.yaml (what dvc repro reads)"),
}

USAGE = """usage: auvid <stage> [--params FILE] [--cfg] [--quiet | --verbose] [key=value | group=option ...]

Stages:
{stages}

Options:
  --params FILE  use an already composed config (params.yaml, as dvc.yaml does) instead of conf/
  --cfg          print the composed config and exit
  -q, --quiet    no progress lines: warnings, errors and the stage's summary line only (CI)
  -v, --verbose  also a line per model, study or run as it finishes
  -h, --help     show this help

Progress: bars in a terminal, a plain line every few percent or 30 s otherwise (conf/config.yaml
`progress`; $AUVID_VERBOSITY=quiet|normal|verbose sets the verbosity of every stage `dvc repro` runs).
Overrides use Hydra syntax, e.g. `auvid denoise denoise.alpha=3` or `auvid simulate study=smoke`.
`auvid launch <stage> [sub] -m ...` runs a stage under Hydra's app runner, for Hydra launchers
(joblib locally, submitit on SLURM), e.g. several `tune worker`s on one shared study.
"""


def usage() -> str:
    width = max(map(len, STAGES))
    lines = [f"  {name:<{width}}  {help_}" for name, (_, help_) in STAGES.items()]
    return USAGE.format(stages="\n".join(lines))


class CliExit(Exception):
    """Stop before any stage runs: help text (code 0, stdout) or a usage error (code 2, stderr)."""

    def __init__(self, text: str, code: int):
        super().__init__(text)
        self.text, self.code = text, code


def parse(argv: list[str]) -> tuple[str, list[str], str | None, bool, list[str], str | None]:
    """Split argv into (stage, positional sub-commands, params file, print-cfg, overrides,
    verbosity from ``--quiet`` / ``--verbose`` or None)."""
    if not argv or argv[0] in {"-h", "--help", "help"}:
        raise CliExit(usage(), 0)
    stage, rest = argv[0], argv[1:]
    if stage not in STAGES:
        raise CliExit(f"auvid: unknown stage {stage!r}\n\n{usage()}", 2)
    params, print_cfg, overrides, subcommands, verbosity = None, False, [], [], None
    it = iter(rest)
    for arg in it:
        if arg in {"-h", "--help"}:
            raise CliExit(f"auvid {stage}: {STAGES[stage][1]}\n\n{usage()}", 0)
        if arg == "--params":
            params = next(it, None)
            if params is None:
                raise CliExit("auvid: --params needs a file", 2)
        elif arg.startswith("--params="):
            params = arg.split("=", 1)[1]
        elif arg == "--cfg":
            print_cfg = True
        elif arg in {"-q", "--quiet"}:
            verbosity = "quiet"
        elif arg in {"-v", "--verbose"}:
            verbosity = "verbose"
        elif arg.startswith("-") and "=" not in arg:
            raise CliExit(f"auvid: unknown option {arg!r}\n\n{usage()}", 2)
        elif "=" in arg or arg.startswith(("~", "+")):
            overrides.append(arg)
        else:
            subcommands.append(arg)
    return stage, subcommands, params, print_cfg, overrides, verbosity


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "launch":  # Hydra's own runner, for launchers (joblib, SLURM)
        from auvid.launch import main as launch_main

        return launch_main(argv[1:], STAGES)
    try:
        stage, subcommands, params, print_cfg, overrides, verbosity = parse(argv)
    except CliExit as exc:
        print(exc.text, file=sys.stdout if exc.code == 0 else sys.stderr)
        return exc.code

    import importlib

    from auvid import progress
    from auvid.config import ConfigError, compose, load_params, to_yaml

    try:
        cfg = load_params(params, overrides) if params else compose(overrides)
        progress.configure_from(cfg, verbosity)
    except (ConfigError, ValueError) as exc:
        print(f"auvid {stage}: {exc}", file=sys.stderr)
        return 2
    if print_cfg:
        print(to_yaml(cfg))
        return 0
    _one_line_warnings(stage)
    module = importlib.import_module(f"auvid.stages.{STAGES[stage][0]}")
    try:
        module.run(cfg, *subcommands)
    except (ConfigError, ValueError, FileNotFoundError, RuntimeError) as exc:
        # Expected failures (bad input, impossible config, unreachable store): one clear line.
        if not _debug():
            print(f"auvid {stage}: error: {exc}", file=sys.stderr)
            return 1
        raise
    return 0


def _one_line_warnings(stage: str) -> None:
    """Warnings as one line naming the stage (``auvid train: warning: ...``), not Python's two
    lines of file, line number and source."""
    import warnings

    def fmt(message, category, filename, lineno, line=None) -> str:
        kind = "" if category is UserWarning else f" ({category.__name__})"
        return f"auvid {stage}: warning{kind}: {message}\n"

    warnings.formatwarning = fmt


def _debug() -> bool:
    import os

    return os.environ.get("AUVID_DEBUG", "") not in {"", "0"}


if __name__ == "__main__":
    raise SystemExit(main())
