"""Start-up cost of the command line: ``auvid --help`` against a bare interpreter start.

Each command runs ``--repeat`` times in a fresh process, alternated; the script prints the median
wall time of each, the ratio to ``python -c pass`` measured in the same run, and which heavy
packages ``--help`` imported (none is expected: each stage imports what it uses when it runs).

    python benchmarks/startup.py [--repeat 15]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time

import numpy as np

HEAVY = ("torch", "lightning", "mlflow", "dvc", "optuna", "pandas", "matplotlib", "hydra")


def wall(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15, help="runs of each command")
    args = ap.parse_args(argv)
    here = os.path.join(os.path.dirname(sys.executable), "auvid")  # this interpreter's script
    exe = here if os.access(here, os.X_OK) else shutil.which("auvid")
    commands = {"python -c pass": [sys.executable, "-c", "pass"],
                "python -m auvid.cli --help": [sys.executable, "-m", "auvid.cli", "--help"]}
    if exe is not None:
        commands["auvid --help"] = [exe, "--help"]
    else:
        print("auvid console script not on PATH: timing `python -m auvid.cli --help` only")
    times = {label: [] for label in commands}
    for _ in range(args.repeat):
        for label, cmd in commands.items():
            times[label].append(wall(cmd))
    base = float(np.median(times["python -c pass"]))
    for label, t in times.items():
        med = float(np.median(t))
        print(f"{label:28s} median {med:.3f} s (min {min(t):.3f}, max {max(t):.3f}; "
              f"{med / base:.1f}x a bare interpreter start), {args.repeat} runs")
    code = ("import sys\nfrom auvid.cli import main\ntry:\n    main(['--help'])\n"
            "except SystemExit:\n    pass\n"
            f"print('HEAVY', sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    print("heavy packages imported by --help:", out.split("HEAVY", 1)[1].strip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
