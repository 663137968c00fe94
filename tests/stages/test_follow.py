"""`auvid follow` end to end on the physics plant in a scratch study, and its failure modes."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from auvid.config import ConfigError, compose
from auvid.control.route import RouteInfeasible
from auvid.control.settings import FollowSettings
from auvid.settings import from_section
from auvid.stages import follow

SHORT_ROUTE = "index,x,y,z\n0,0,0,10\n1,30,5,12\n2,45,30,12\n"


def write_route(study_dir, text=SHORT_ROUTE):
    route = study_dir / "data" / "route"
    route.mkdir(parents=True, exist_ok=True)
    (route / "waypoints.csv").write_text(text)
    (route / "route.json").write_text(json.dumps({"planner": "test"}))


def test_stage_follows_the_route_and_writes_everything(study_dir):
    import mlflow

    write_route(study_dir)
    cfg = compose(["study=smoke", "follow.plants=[physics]", "follow.guidance.physics=[los,ilos]",
                   "follow.time_limit_s=60"])
    follow.run(cfg)
    errors = pd.read_csv(study_dir / "reports/tables/following_errors.csv")
    assert len(errors) == 4  # 2 currents x 2 guidance variants
    assert set(errors["status"]) == {"reached"}, errors[["status", "message"]]
    calm = errors[(errors.current_kn == 0) & (errors.guidance == "los")].iloc[0]
    assert calm.rms_e_y_m < 2.0 and calm.rms_e_z_m < 1.0
    # the 0.5 kn current from 135 deg pushes harder than no current
    los = errors[errors.guidance == "los"].set_index("current_kn")
    assert los.loc[0.5, "rms_e_y_m"] > los.loc[0.0, "rms_e_y_m"]
    series = pd.read_parquet(study_dir / "reports/following/physics_los_0.5kn.parquet")
    assert {"t", "x", "y", "z", "delta1", "delta2", "e_y", "e_z"} <= set(series.columns)
    assert np.isfinite(series[["x", "e_y"]].to_numpy()).all()
    figs = sorted(p.name for p in (study_dir / "reports/figures/following").glob("*.png"))
    assert "track_physics_los.png" in figs and len(figs) == 6
    metrics = json.loads((study_dir / "reports/metrics/following.json").read_text())
    assert metrics["physics_los"]["0.0kn"]["reached"] is True
    wps = pd.read_csv(study_dir / "reports/tables/following_waypoints.csv")
    assert len(wps) == 4 * 3
    goal = wps[(wps.waypoint == 2) & (wps.guidance == "los")]
    assert (goal.closest_approach_m <= 5.0).all()  # reached: inside the acceptance radius
    gap = pd.read_csv(study_dir / "reports/tables/following_model_gap.csv")
    assert gap.empty  # no learned plant in this study
    runs = mlflow.search_runs(experiment_names=[cfg.study_name])
    assert len(runs) == 3  # the stage run and one nested run per current speed
    assert runs["tags.current_kn"].dropna().astype(float).tolist().count(0.5) == 1


def test_missing_route_names_the_file(study_dir):
    with pytest.raises(FileNotFoundError, match="waypoints.csv"):
        follow.run(compose(["study=smoke"]))


def test_bad_route_file_names_the_column(study_dir):
    write_route(study_dir, "index,x,y\n0,0,0\n1,1,1\n")
    with pytest.raises(ValueError, match=r"missing column\(s\) \['z'\]"):
        follow.run(compose(["study=smoke"]))


def test_infeasible_route_is_refused_or_flagged(study_dir):
    # too deep: refused before any simulation
    write_route(study_dir, "index,x,y,z\n0,0,0,10\n1,40,0,10\n2,80,0,150\n")
    with pytest.raises(RouteInfeasible, match="waypoint 2 depth 150.0 m"):
        follow.run(compose(["study=smoke", "follow.feasibility=error"]))
    # a hairpin tighter than the (given) turning circle: refused, or flagged in the table
    write_route(study_dir, "index,x,y,z\n0,0,0,10\n1,40,0,10\n2,38,2,10\n")
    hairpin = ["study=smoke", "follow.plants=[physics]", "follow.turning_radius_m=6.0",
               "follow.autopilot.signs=[-1,-1]", "follow.time_limit_s=5"]
    with pytest.raises(RouteInfeasible, match="waypoint 1.*turning radius 6.0 m"):
        follow.run(compose(hairpin + ["follow.feasibility=error"]))
    assert not (study_dir / "reports/tables/following_errors.csv").exists()
    follow.run(compose(hairpin))
    errors = pd.read_csv(study_dir / "reports/tables/following_errors.csv")
    assert (errors.route_problems == 1).all() and not errors.reached.any()
    assert errors.route_notes.str.contains("turning radius 6.0 m").all()
    # a leg diving more steeply than the physics plant can glide at (here: fins limited to 2 deg)
    write_route(study_dir, "index,x,y,z\n0,0,0,10\n1,40,0,10\n2,80,0,30\n")
    steep = ["study=smoke", "follow.plants=[physics]", "follow.autopilot.max_deg=2",
             "follow.autopilot.signs=[-1,-1]", "follow.time_limit_s=5"]
    with pytest.raises(RouteInfeasible, match=r"leg 1 \(1->2\) dives at 26.6 deg.*steepest steady dive"):
        follow.run(compose(steep + ["follow.feasibility=error"]))


def test_follow_config_is_checked_before_any_work(study_dir):
    write_route(study_dir)
    # refused when composing, before any work
    with pytest.raises(ConfigError, match=r"compare_methods \['dbo-dtcn'\] repeats"):
        compose(["study=smoke", "follow.compare_methods=[dbo-dtcn]"])
    with pytest.raises(ConfigError, match=r"follow.guidance.compare\[0\]='pursuit'"):
        compose(["study=smoke", "follow.guidance.compare=[pursuit]"])
    with pytest.raises(ConfigError, match=r"follow.guidance.learned must be a non-empty"):
        compose(["study=smoke", "follow.guidance.learned=[]"])
    with pytest.raises(ConfigError, match=r"follow.currents.speeds_kn\[1\]=-1: Input should be greater than or equal to 0"):
        compose(["study=smoke", "follow.currents.speeds_kn=[0.1,-1]"])
    with pytest.raises(ConfigError, match=r"follow.output_dir: unknown key"):
        compose(["study=smoke", "+follow.output_dir=reports/following"])
    assert not (study_dir / "reports").exists()
    f = from_section(FollowSettings, compose(["study=smoke"]).follow, "follow")
    assert f.guidance_of("learned-dtcn") == ("los",) and f.guidance_of("physics") == ("los",)
