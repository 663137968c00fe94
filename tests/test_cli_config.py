"""The CLI answers fast and the committed params.yaml is what conf/ composes to."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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


def test_console_script_help(repo_root):
    """The installed script runs; its start-up time is measured by benchmarks/startup.py."""
    exe = Path(sys.executable).with_name("auvid")  # the script installed with this interpreter
    if not exe.exists():
        pytest.skip(f"no console script next to {sys.executable}")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, cwd=repo_root)
    assert proc.returncode == 0 and "denoise" in proc.stdout


def test_parse_splits_overrides_and_subcommands():
    stage, sub, params, cfg, overrides, verbosity = parse(
        ["tune", "worker", "tune.sampler=dbo", "--params", "params.yaml"])
    assert (stage, sub, params, cfg, overrides, verbosity) == (
        "tune", ["worker"], "params.yaml", False, ["tune.sampler=dbo"], None)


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


# the sections whose typed settings live in these modules (conf/ is their only home)
TYPED = ("study", "paths", "tracking", "maneuvers", "simulate", "denoise", "follow")


@pytest.mark.parametrize("profile", ["default", "smoke", "paper"])
def test_every_profile_builds_the_typed_settings(study_dir, profile):
    from auvid.settings import SCHEMAS, from_section, schema_class

    cfg = compose([f"study={profile}"])
    for key in TYPED:
        settings = from_section(schema_class(SCHEMAS[key]), cfg[key], key)
        assert type(settings).__name__.endswith("Settings")


def test_typed_settings_refuse_unknown_and_missing_keys(study_dir):
    from auvid.settings import SCHEMAS, SettingsError, from_section, schema_class

    overrides = ["+follow.los.lookahed_m=3", "~simulate.settle_s", "+paths.typo=x"]
    with pytest.raises(ConfigError, match=r"follow.los.lookahed_m|simulate.settle_s|paths.typo"):
        compose(overrides)
    cfg = compose(overrides, validate=False)
    for key, message in (("follow", r"follow.los.lookahed_m: unknown key"),
                         ("simulate", r"simulate.settle_s is missing"),
                         ("paths", r"paths.typo: unknown key")):
        with pytest.raises(SettingsError, match=message):
            from_section(schema_class(SCHEMAS[key]), cfg[key], key)


def test_settings_modules_are_import_light(repo_root):
    modules = sorted({path.split(":")[0] for path in _schema_paths()})
    code = (f"import sys; [__import__(m) for m in {modules!r}]; "
            "heavy=[m for m in ('torch','mlflow','optuna','lightning','pandas','pywt','scipy',"
            "'matplotlib','hydra') if m in sys.modules]; print('HEAVY', heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=repo_root,
                         check=True).stdout
    assert "HEAVY []" in out, (modules, out)


def _schema_paths() -> list[str]:
    from auvid.settings import SCHEMAS

    return [SCHEMAS[key] for key in TYPED]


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


def test_study_profiles_select_exactly_the_profile_files_that_exist(repo_root):
    """conf/study/<p>.yaml overrides a group to <p> iff conf/<group>/<p>.yaml exists, and no
    profile file is empty (a copy of its group's default): a group without one keeps its default."""
    conf = repo_root / "conf"
    for study in ("paper", "smoke"):
        defaults = yaml.safe_load((conf / "study" / f"{study}.yaml").read_text())["defaults"]
        overrides = {k.removeprefix("override /"): v for d in defaults if isinstance(d, dict)
                     for k, v in d.items()}
        for group, option in overrides.items():
            assert (conf / group / f"{option}.yaml").is_file(), (study, group, option)
        for path in conf.glob(f"*/{study}.yaml"):
            group = path.parent.name
            if group in ("study", "maneuvers"):  # maneuvers/paper.yaml is the test list itself
                continue
            assert overrides.get(group) == study, f"conf/study/{study}.yaml does not select {path}"
            body = {k: v for k, v in (yaml.safe_load(path.read_text()) or {}).items()
                    if k != "defaults"}
            assert body, f"{path} only repeats its default: remove it"


def _manifest(folder, vehicle):
    import json

    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(json.dumps({"vehicle": vehicle, "tests": []}))


def test_compose_refuses_logs_of_a_described_vehicle_composed_with_another(study_dir, capsys):
    _manifest(study_dir / "data/imported", "kvlcc2")
    assert main(["compose", "paths.raw=data/imported"]) == 1
    err = capsys.readouterr().err.strip()
    assert err == ("auvid compose: error: data/imported/manifest.json records vehicle 'kvlcc2' but "
                   "the composed vehicle is 'remus100': add vehicle=kvlcc2 "
                   "(conf/vehicle/kvlcc2.yaml)")
    assert not (study_dir / "params.yaml").exists()  # nothing written
    assert main(["compose", "paths.raw=data/imported", "vehicle=kvlcc2"]) == 0
    assert yaml.safe_load((study_dir / "params.yaml").read_text())["vehicle"]["name"] == "kvlcc2"


def test_compose_notes_logs_of_a_vehicle_conf_does_not_describe(study_dir, capsys):
    _manifest(study_dir / "data/imported", "imported")
    assert main(["compose", "paths.raw=data/imported"]) == 0
    out = capsys.readouterr().out
    assert ("[compose] note: data/imported/manifest.json records vehicle 'imported', which "
            "conf/vehicle/ does not describe") in out
    assert "the physics-based pieces use vehicle 'remus100'" in out
