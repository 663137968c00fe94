"""benchmarks/compare_runs.py: equal runs compare equal, a changed result cell or model file is
reported (exit 1), and timing columns and keys are listed but not compared."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).parents[2] / "benchmarks" / "compare_runs.py"


def run(tmp_path: Path, name: str, rmse: float = 0.5, wall: float = 1.0, weights: bytes = b"w",
        info_wall: float = 3.0) -> Path:
    root = tmp_path / name
    (root / "reports/tables").mkdir(parents=True)
    (root / "reports/tables/accuracy.csv").write_text(f"method,rmse,wall_s\ndtcn,{rmse},{wall}\n")
    (root / "models/dtcn/s0").mkdir(parents=True)
    (root / "models/dtcn/s0/model.pt").write_bytes(weights)
    (root / "models/dtcn/s0/model.json").write_text(json.dumps({"lr": 0.01, "wall_s": info_wall}))
    return root


def compare(a: Path, b: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), str(a), str(b), "--models"],
                          capture_output=True, text=True)


def test_equal_runs_and_timing_only_differences_pass(tmp_path):
    out = compare(run(tmp_path, "a"), run(tmp_path, "b", wall=9.0, info_wall=7.0))
    assert out.returncode == 0, out.stdout
    assert "accuracy.csv: identical (timing columns not compared: wall_s)" in out.stdout
    assert "models/dtcn/s0/model.json: timing keys differ only (wall_s)" in out.stdout
    assert "2 model files, 0 differ, 1 in timing keys only" in out.stdout


def test_a_changed_cell_or_model_file_fails(tmp_path):
    a = run(tmp_path, "a")
    out = compare(a, run(tmp_path, "b", rmse=0.51))
    assert out.returncode == 1 and "row 0 rmse: 0.5 vs 0.51" in out.stdout
    out = compare(a, run(tmp_path, "c", weights=b"v"))
    assert out.returncode == 1 and "models/dtcn/s0/model.pt: differs" in out.stdout
    c = run(tmp_path, "d")
    (c / "models/dtcn/s0/model.json").write_text(json.dumps({"lr": 0.02, "wall_s": 3.0}))
    out = compare(a, c)
    assert out.returncode == 1 and "models/dtcn/s0/model.json: differs (lr)" in out.stdout


def test_torch_files_compare_by_tensor_and_key(tmp_path):
    import torch

    a, b = run(tmp_path, "a"), run(tmp_path, "b")
    for root, wall in ((a, 1.0), (b, 2.0)):
        torch.save({"state_dict": {"w": torch.ones(3)}, "info": {"wall_s": wall, "log": f"{wall} it/s"}},
                   root / "models/dtcn/s0/net.pt")
    out = compare(a, b)
    assert out.returncode == 0 and "net.pt: timing keys differ only (info.log, info.wall_s)" in out.stdout
    torch.save({"state_dict": {"w": torch.zeros(3)}, "info": {"wall_s": 2.0, "log": ""}},
               b / "models/dtcn/s0/net.pt")
    out = compare(a, b)
    assert out.returncode == 1 and "net.pt: differs (state_dict.w)" in out.stdout
