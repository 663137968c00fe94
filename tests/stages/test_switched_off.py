"""``plan.enabled`` / ``follow.enabled``: a switched-off stage writes placeholders of its declared
DVC outputs that say why, the report skips them and says the stage did not run."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml

from auvid.artifacts import NOT_RUN
from auvid.cli import main
from auvid.config import ConfigError, compose
from auvid.reporting.claims import load_tables
from auvid.settings import SettingsError


def _declared_outs(repo_root, stage: str, paths: dict) -> list[str]:
    outs = []
    spec = yaml.safe_load((repo_root / "dvc.yaml").read_text())["stages"][stage]
    for section in ("outs", "metrics", "plots"):
        for entry in spec.get(section, []):
            name = next(iter(entry)) if isinstance(entry, dict) else entry
            for key, value in paths.items():
                name = name.replace(f"${{paths.{key}}}", value)
            outs.append(name)
    return outs


OFF = ["simulate.enabled=false", "benchmark.enabled=false", "plan.enabled=false",
       "follow.enabled=false"]


@pytest.mark.parametrize("stage, group", [("plan", "plan"), ("follow", "follow"),
                                          ("simulate", "simulate"),
                                          ("benchmark-samplers", "benchmark")])
def test_switched_off_stage_writes_every_declared_output_as_a_placeholder(study_dir, repo_root,
                                                                           stage, group):
    # follow alone cannot be switched on without a route: all off, as the identify profile does
    assert main([stage, *OFF]) == 0
    paths = dict(compose([]).paths)
    outs = _declared_outs(repo_root, stage, paths)
    assert outs
    for out in outs:
        path = study_dir / out
        assert path.exists(), out
        if path.is_dir():
            assert f"{group}.enabled: false" in (path / "NOT_RUN.txt").read_text()
        elif path.suffix == ".csv":
            assert pd.read_csv(path)[NOT_RUN].str.contains(f"{group}.enabled: false").all()
        elif path.suffix == ".json":
            assert f"{group}.enabled: false" in json.loads(path.read_text())[NOT_RUN]
    # the report reads no placeholder as a table, and a placeholder is no dataset
    assert not {"table8_planning", "following_errors", "sampler_benchmark"} & \
        set(load_tables(study_dir / paths["tables"]))
    if stage == "simulate":
        from auvid.data.schema import DatasetError, read_manifest

        with pytest.raises(DatasetError, match=r"data/raw holds no dataset: stage simulate did not "
                                               r"run: switched off .*\(point paths.raw at your"):
            read_manifest(study_dir / "data/raw")


def test_simulate_switched_off_never_overwrites_an_imported_dataset(study_dir):
    from auvid.data.schema import Manifest, TestInfo, write_dataset
    from auvid.stages import simulate

    frame = pd.DataFrame({c: [0.0, 0.1] for c in ("t", "u", "v", "w", "p", "q", "r", "x", "y",
                                                   "z", "phi", "theta", "psi", "delta1", "delta2")})
    write_dataset(study_dir / "data/imported",
                  Manifest([TestInfo("a", "hzz", "train")], source="import"), {"a": frame})
    with pytest.raises(ConfigError, match="data/imported holds a 'import' dataset"):
        simulate.run(compose(["simulate.enabled=false", "paths.raw=data/imported"]))
    assert (study_dir / "data/imported/a.parquet").is_file()


def test_follow_without_a_plan_names_the_setting(study_dir):
    from auvid.stages import follow

    with pytest.raises(ConfigError, match="plan.enabled is false: set follow.enabled: false"):
        follow.run(compose(["plan.enabled=false"]))


def test_identify_profile_switches_plan_and_follow_off_and_the_flags_are_typed():
    cfg = compose(["study=identify"])
    assert cfg.plan.enabled is False and cfg.follow.enabled is False
    assert cfg.simulate.enabled is False and cfg.benchmark.enabled is False
    assert cfg.study.profile == "identify" and list(cfg.tune.objective.holdout) == []
    default = compose([])
    assert default.plan.enabled is True and default.follow.enabled is True
    assert default.simulate.enabled is True and default.benchmark.enabled is True
    with pytest.raises((ConfigError, SettingsError), match="plan.enabled='maybe': Input should be a valid boolean"):
        compose(["plan.enabled=maybe"])
