"""Writing outputs so that a crash never leaves something DVC could mistake for complete.

Every file or folder a stage produces goes through here: written under a temporary name beside
its destination, then renamed into place in one step.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file beside it and one rename.

    The file gets the permissions of any newly created file (0666 less the process umask), not
    the 0600 of ``tempfile.mkstemp``, so outputs stay readable where the umask allows it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _staging_name(path, ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the kernel applies the umask
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def _staging_name(path: Path, suffix: str) -> Path:
    """A fresh hidden name beside ``path`` (``.<name>.<random>.<suffix>``); ignored by .gitignore."""
    return path.with_name(f".{path.name}.{secrets.token_hex(6)}{suffix}")


def write_json(path: Path, data: Any) -> Path:
    return atomic_write_text(Path(path), json.dumps(_jsonable(data), indent=2, sort_keys=True) + "\n")


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def write_csv(path: Path, frame) -> Path:
    """Write a pandas DataFrame as CSV atomically (floats at full precision)."""
    return atomic_write_text(Path(path), frame.to_csv(index=False))


def save_figure(fig, path: Path, dpi: int = 110) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def figure_dir(paths, stage: str) -> Path:
    """``<paths.figures>/<stage>`` (``paths``: ``auvid.config.PathSettings``), created: it is a
    DVC output even when figures are switched off."""
    folder = Path(paths.figures) / stage
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@contextlib.contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """Yield an empty staging folder; on success it replaces ``path`` whole, on error it vanishes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staging = _staging_name(path, ".partial")
    os.mkdir(staging, 0o777)  # like any new folder (umask applied), not mkdtemp's 0700
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    old = None
    if path.exists():
        old = path.with_name(f".{path.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(path, old)
    os.replace(staging, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# The one column of a placeholder table: a switched-off stage's CSV outputs say why they are empty.
NOT_RUN = "not_run"


def write_placeholders(why: str, files: list[Path] = (), dirs: list[Path] = ()) -> list[Path]:
    """Write a switched-off stage's declared outputs as small placeholders that say ``why`` (so
    that ``dvc repro`` completes): a ``.csv`` gets one column ``not_run``, a ``.json`` the key
    ``not_run``, a folder a ``NOT_RUN.txt``; any older content is replaced."""
    import pandas as pd

    written = []
    for path in map(Path, files):
        if path.suffix == ".csv":
            written.append(write_csv(path, pd.DataFrame({NOT_RUN: [why]})))
        elif path.suffix == ".json":
            written.append(write_json(path, {NOT_RUN: why}))
        else:
            written.append(atomic_write_text(path, why + "\n"))
    for folder in map(Path, dirs):
        with atomic_dir(folder) as staging:
            atomic_write_text(Path(staging) / "NOT_RUN.txt", why + "\n")
        written.append(folder)
    return written


def is_placeholder(frame) -> bool:
    """Whether a table read back is a switched-off stage's placeholder."""
    return list(frame.columns) == [NOT_RUN]


# Files that ``dvc repro`` (or ``dvc exp run``) itself rewrites: a change there is the pipeline's
# output, not a local edit of the source, so it does not make a commit ``-dirty``.
PIPELINE_OUTPUTS = ("dvc.lock", "reports", "params.yaml")


def git_commit(cwd: Path | None = None, outputs: tuple[str, ...] = PIPELINE_OUTPUTS) -> str:
    """The current commit, with ``-dirty`` when a tracked source file differs from it.

    Changes under ``outputs`` (paths from the repository root) are not counted, nor are untracked
    files (as ``git describe --dirty``); ``unknown`` outside git.
    """
    try:
        rev = _git(["rev-parse", "HEAD"], cwd).strip()
        dirty = _git(["status", "--porcelain", "--untracked-files=no", "--", ":(top)",
                      *(f":(top,exclude){p}" for p in outputs)], cwd)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + ("-dirty" if dirty.strip() else "")


def git_changed_outputs(cwd: Path | None = None,
                        outputs: tuple[str, ...] = PIPELINE_OUTPUTS) -> list[str]:
    """The tracked files under ``outputs`` that differ from the commit (empty outside git)."""
    try:
        lines = _git(["status", "--porcelain", "--untracked-files=no", "--",
                      *(f":(top){p}" for p in outputs)], cwd)
    except (OSError, subprocess.CalledProcessError):
        return []
    return sorted(line[3:] for line in lines.splitlines() if line.strip())


def _git(args: list[str], cwd: Path | None) -> str:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                          check=True).stdout


def dir_hash(path: Path) -> str:
    """Content hash of a file or folder, as DVC records it in ``dvc.lock`` when it can be found there.

    Falls back to an md5 over (relative path, file md5) pairs, prefixed ``auvid-md5:`` so that the
    two are never confused.
    """
    import hashlib

    path = Path(path)
    wanted = os.path.normpath(str(path))
    for out in dvc_lock_outs():
        if os.path.normpath(out.get("path", "")) == wanted and out.get("md5"):
            if _matches_lock(path, out):
                return out["md5"]
    digest = hashlib.md5()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for f in files:
        digest.update(str(f.relative_to(path) if f != path else f.name).encode())
        digest.update(hashlib.md5(f.read_bytes()).digest())
    return "auvid-md5:" + digest.hexdigest()


def dvc_lock_outs(lock: Path = Path("dvc.lock"), sections: tuple[str, ...] = ("outs",)) -> list[dict]:
    """Every output entry (path, md5, size, nfiles) recorded in ``dvc.lock`` (``sections``
    ``("deps", "outs")``: the dependencies too); empty without one."""
    if not Path(lock).is_file():
        return []
    import yaml

    stages = (yaml.safe_load(Path(lock).read_text()) or {}).get("stages", {})
    return [entry for stage in stages.values() for section in sections
            for entry in stage.get(section, []) or []]


def _matches_lock(path: Path, out: dict) -> bool:
    """A dvc.lock entry describes ``path`` as it is now (same file count and size)."""
    if not path.exists():
        return False
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    size = sum(f.stat().st_size for f in files)
    nfiles = out.get("nfiles", 1 if path.is_file() else None)
    return out.get("size") == size and (nfiles is None or nfiles == len(files))
