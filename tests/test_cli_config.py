"""The CLI answers fast and the committed params.yaml is what conf/ composes to."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
import yaml

from auvid.cli import STAGES, main, parse
from auvid.config import ConfigError, compose, load_params


def test_help_lists_every_stage_without_heavy_imports(repo_root):
    code = ("import sys, time; t=time.perf_counter(); from auvid.cli import main; main(['--help']); "
            "heavy=[m for m in ('torch','mlflow','dvc','lightning','optuna') if m in sys.modules]; "
            "print('HEAVY', heavy); print('SECONDS', time.perf_counter()-t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=repo_root,
                         check=True).stdout
    for stage in STAGES:
        assert stage in out
    assert "HEAVY []" in out


def test_console_script_help_is_fast(repo_root):
    exe = __import__("shutil").which("auvid")
    if exe is None:
        pytest.skip("console script not on PATH")
    start = time.perf_counter()
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, cwd=repo_root)
    elapsed = time.perf_counter() - start
    assert proc.returncode == 0 and "denoise" in proc.stdout
    assert elapsed < 5.0  # generous bound for a loaded CI machine; measured well under 1 s


def test_parse_splits_overrides_and_subcommands():
    stage, sub, params, cfg, overrides = parse(["tune", "worker", "tune.sampler=dbo", "--params",
                                                 "params.yaml"])
    assert (stage, sub, params, cfg, overrides) == ("tune", ["worker"], "params.yaml", False,
                                                    ["tune.sampler=dbo"])


def test_unknown_stage_is_an_error(capsys):
    assert main(["nonsense"]) == 2
    assert "unknown stage 'nonsense'" in capsys.readouterr().err


def test_bad_override_names_the_key(study_dir):
    with pytest.raises(ConfigError, match="study=nope"):
        compose(["study=nope"])


def test_profiles_compose(study_dir):
    for profile in ("default", "smoke", "paper"):
        cfg = compose([f"study={profile}"])
        assert cfg.study.profile == profile


def test_params_yaml_matches_conf(repo_root, monkeypatch):
    monkeypatch.chdir(repo_root)
    composed = yaml.safe_load(__import__("auvid.config", fromlist=["to_yaml"]).to_yaml(compose([])))
    committed = yaml.safe_load((repo_root / "params.yaml").read_text())
    assert committed == composed, "params.yaml is stale: run `auvid compose`"


def test_load_params_applies_dotlist(repo_root, tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text((repo_root / "params.yaml").read_text())
    cfg = load_params(p, ["seed=7"])
    assert cfg.seed == 7
    with pytest.raises(ConfigError, match="only key=value"):
        load_params(p, ["+new=1"])
