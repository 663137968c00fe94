"""The plan stage's typed settings: every profile of conf/plan builds, the defaults of the planning
code agree with conf/, and bad keys and values are errors naming them."""

import dataclasses

import pytest
from omegaconf import OmegaConf

from auvid.config import compose
from auvid.planning.search import DEFAULT_HEURISTIC, HEURISTICS, PLANNERS
from auvid.planning.settings import Heuristics, PlanSettings
from auvid.settings import SCHEMAS, SettingsError, from_section, schema_class


@pytest.fixture(scope="module")
def plan_section(repo_root):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("AUVID_CONF_DIR", str(repo_root / "conf"))
        return OmegaConf.to_container(compose([]).plan, resolve=True)


def _build(section, **changes):
    data = dict(section)
    for key, value in changes.items():
        head, _, tail = key.partition("__")
        data[head] = {**data[head], tail: value} if tail else value
    return from_section(PlanSettings, data, "plan")


def test_every_plan_profile_builds(repo_root, monkeypatch):
    monkeypatch.setenv("AUVID_CONF_DIR", str(repo_root / "conf"))
    assert schema_class(SCHEMAS["plan"]) is PlanSettings
    for profile in sorted(p.stem for p in (repo_root / "conf" / "plan").glob("*.yaml")):
        s = from_section(PlanSettings, compose([f"plan={profile}"]).plan, "plan")
        assert s.planners and s.route_planner in s.planners


def test_defaults_agree_with_the_planning_code(plan_section):
    s = _build(plan_section)
    assert dataclasses.asdict(s.heuristic) == DEFAULT_HEURISTIC
    assert set(dataclasses.asdict(s.heuristic)) == set(PLANNERS)
    assert {f.name for f in dataclasses.fields(Heuristics)} == set(PLANNERS)
    units, start, goal = s.endpoints()
    assert units == "grid" and start == (15, 78, 3) and all(type(v) is int for v in start)
    assert s.enc.start == (-122.4382, 47.3193, 20.0)  # coordinates stay floats
    assert s.sea is s.synthetic and s.margins.min_depth == 4.0


def test_bad_plan_settings_name_the_key(plan_section):
    with pytest.raises(SettingsError, match=r"plan\.heuristic\.astar='manhattan'"):
        _build(plan_section, heuristic__astar="manhattan")
    assert set(HEURISTICS) == {"octile", "euclidean"}
    with pytest.raises(SettingsError, match=r"plan\.heuristic\.dijkstra"):
        _build(plan_section, heuristic__dijkstra="octile")
    with pytest.raises(SettingsError, match=r"plan\.planners\[1\]='rrt'"):
        _build(plan_section, planners=["astar", "rrt"])
    with pytest.raises(SettingsError, match="route_planner 'theta' is not in plan.planners"):
        _build(plan_section, planners=["astar", "lazy_theta"], route_planner="theta")
    with pytest.raises(SettingsError, match="plan.enc_path"):
        _build(plan_section, source="enc")
    with pytest.raises(SettingsError, match="plan.start and plan.goal are needed"):
        _build(plan_section, source="bathymetry", bathymetry_path="x.nc")
    with pytest.raises(SettingsError, match=r"plan\.margins\.clearance=-1.0: Input should be greater than or equal to 0"):
        _build(plan_section, margins__clearance=-1.0)
    with pytest.raises(SettingsError, match=r"plan\.margins\.inflation is missing"):
        data = dict(plan_section, margins={"min_depth": 4.0, "clearance": 3.0})
        from_section(PlanSettings, data, "plan")
