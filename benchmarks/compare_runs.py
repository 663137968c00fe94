"""Same commit, same result? Compare the result tables of two study runs.

    python benchmarks/compare_runs.py RUN_A RUN_B [--rtol 0] [--atol 0] [--models]

RUN_A and RUN_B are two study folders (e.g. two fresh clones after ``make study``). Every CSV under
``reports/tables`` of either is compared cell by cell: equal strings, and numbers equal within
``--rtol``/``--atol`` (default: bit for bit). Columns that measure wall-clock time (names with
``wall``, ``time_s``, ``duration``, ``planning_time``) are listed but not compared: they measure
the machine, not the result. With ``--models``, every file under ``models/`` is compared too:
byte for byte, and a JSON or PyTorch (``.pt``) file that differs is listed with the keys whose
values differ; timing keys (as above, and ``log``: a training library's progress text with its
rates) are listed apart. Prints one line per table and the differing cells; exit status 1
when a result differs.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

TIMING = re.compile(r"wall|time_s$|_time_s|duration|planning_time|windows_per_s|ms_per")


def compare(a: Path, b: Path, rtol: float, atol: float) -> list[str]:
    import pandas as pd

    fa, fb = pd.read_csv(a), pd.read_csv(b)
    out = []
    if list(fa.columns) != list(fb.columns):
        return [f"columns differ: {list(fa.columns)} vs {list(fb.columns)}"]
    if len(fa) != len(fb):
        return [f"{len(fa)} vs {len(fb)} rows"]
    for col in fa.columns:
        if TIMING.search(col):
            continue
        x, y = fa[col], fb[col]
        if pd.api.types.is_numeric_dtype(x) and pd.api.types.is_numeric_dtype(y):
            xv, yv = x.to_numpy(float), y.to_numpy(float)
            same = np.isclose(xv, yv, rtol=rtol, atol=atol, equal_nan=True) | (xv == yv)
        else:
            # missing on both sides is equal (pandas' string dtype keeps NaN through astype)
            same = ((x.isna() & y.isna()) | (x.astype(str) == y.astype(str)).fillna(False)).to_numpy()
        for i in np.flatnonzero(~same)[:5]:
            va, vb = (v.item() if isinstance(v, np.generic) else v for v in (x.iloc[i], y.iloc[i]))
            out.append(f"row {i} {col}: {va!r} vs {vb!r}")
        if (~same).sum() > 5:
            out.append(f"... {int((~same).sum())} cells of {col} differ")
    return out


TIMING_KEY = re.compile(TIMING.pattern + r"|^log$")


def json_diffs(a, b, where: str = "") -> list[str]:
    """Dotted keys whose values differ between two parsed JSON documents (or two ``torch.load``
    results: tensors compared exactly, NaN equal to NaN)."""
    torch = sys.modules.get("torch")  # loaded only where a .pt file was read
    if torch is not None and isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor):
        same = a.shape == b.shape and a.dtype == b.dtype and (
            torch.equal(a, b) or (a.is_floating_point() and bool(
                torch.isclose(a, b, rtol=0, atol=0, equal_nan=True).all())))
        return [] if same else [where or "(root)"]
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return []
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            out += (json_diffs(a[k], b[k], f"{where}.{k}".lstrip(".")) if k in a and k in b
                    else [f"{where}.{k}".lstrip(".") + " (only in one)"])
        return out
    if isinstance(a, list | tuple) and isinstance(b, list | tuple) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in json_diffs(x, y, f"{where}[{i}]")]
    return [] if a == b else [where or "(root)"]


def _torch_load(path: Path):
    import torch

    return torch.load(path, map_location="cpu", weights_only=False)


LOADERS = {".json": lambda p: json.loads(p.read_text()), ".pt": _torch_load}


def load(path: Path):
    return LOADERS[path.suffix](path)


def compare_models(a: Path, b: Path) -> int:
    """Files under ``a`` and ``b`` (two ``models/`` folders) compared; the number that differ."""
    files = sorted({p.relative_to(a) for p in a.rglob("*") if p.is_file()}
                   | {p.relative_to(b) for p in b.rglob("*") if p.is_file()})
    bad = timing_only = 0
    for rel in files:
        fa, fb = a / rel, b / rel
        if not fa.is_file() or not fb.is_file():
            print(f"models/{rel}: only in {'A' if fa.is_file() else 'B'}")
            bad += 1
        elif fa.read_bytes() != fb.read_bytes():
            try:
                keys = json_diffs(*(load(f) for f in (fa, fb))) if rel.suffix in LOADERS else []
            except Exception:  # not readable as its suffix says: the bytes differ, no more known
                keys = []
            results = [k for k in keys if not TIMING_KEY.search(k.rsplit(".", 1)[-1])]
            if keys and not results:
                timing_only += 1
                print(f"models/{rel}: timing keys differ only ({', '.join(keys[:5])})")
                continue
            print(f"models/{rel}: differs" + (f" ({', '.join(results[:8])})" if results else ""))
            bad += 1
    print(f"{len(files)} model files, {bad} differ, {timing_only} in timing keys only")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a")
    ap.add_argument("run_b")
    ap.add_argument("--rtol", type=float, default=0.0)
    ap.add_argument("--atol", type=float, default=0.0)
    ap.add_argument("--models", action="store_true", help="also compare every file under models/")
    args = ap.parse_args()
    ta, tb = Path(args.run_a) / "reports/tables", Path(args.run_b) / "reports/tables"
    names = sorted({p.name for p in ta.glob("*.csv")} | {p.name for p in tb.glob("*.csv")})
    bad = 0
    for name in names:
        if not (ta / name).is_file() or not (tb / name).is_file():
            print(f"{name}: only in {'A' if (ta / name).is_file() else 'B'}")
            bad += 1
            continue
        diffs = compare(ta / name, tb / name, args.rtol, args.atol)
        import pandas as pd

        skipped = [c for c in pd.read_csv(ta / name, nrows=0).columns if TIMING.search(c)]
        print(f"{name}: {'identical' if not diffs else f'{len(diffs)} difference(s)'}"
              + (f" (timing columns not compared: {', '.join(skipped)})" if skipped else ""))
        for d in diffs:
            print(f"    {d}")
        bad += bool(diffs)
    print(f"{len(names)} tables, {bad} differ (rtol {args.rtol}, atol {args.atol})")
    if args.models:
        bad += compare_models(Path(args.run_a) / "models", Path(args.run_b) / "models")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
