"""`auvid import`: column/unit mapping, velocity frames, missing DOFs, the signal-based unit checks,
and every bad-input error with the message it gives (file, column, row, the fix)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from auvid.cli import main, usage
from auvid.data.importer import ImportSettings, import_logs
from auvid.data.schema import DatasetError, read_dataset
from auvid.settings import SettingsError, from_section

REPO = Path(__file__).resolve().parents[2]
DEFAULT = yaml.safe_load((REPO / "conf" / "importer" / "default.yaml").read_text())
KN = 1852.0 / 3600.0


def settings(**over) -> ImportSettings:
    """The repository's conf/importer/default.yaml with ``over`` merged in (mappings key by key)."""
    data = copy.deepcopy(DEFAULT)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict) and key != "tests":
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return from_section(ImportSettings, data, "importer")


def _log(n=200, dt=0.1, rudder_deg=10.0) -> pd.DataFrame:
    """A consistent log: psi integrates r, phi integrates p, x/y integrate the velocity."""
    t = np.arange(n) * dt
    u, v = np.full(n, 3.0 * KN), 0.05 * np.sin(t)
    r_dps = 2 * np.sin(0.3 * t)  # small, as a ship's: forgetting 'deg' keeps it under 3.5 rad/s
    psi_deg = 355 + (2 / 0.3) * (1 - np.cos(0.3 * t))
    p_dps, phi_deg = 1.4 * 0.8 * np.cos(0.8 * t), 1.4 * np.sin(0.8 * t)  # under 1.57 "rad"
    psi = np.deg2rad(psi_deg)
    vn, ve = u * np.cos(psi) - v * np.sin(psi), u * np.sin(psi) + v * np.cos(psi)
    x = np.concatenate([[0], np.cumsum(0.5 * (vn[1:] + vn[:-1]) * dt)])
    y = np.concatenate([[0], np.cumsum(0.5 * (ve[1:] + ve[:-1]) * dt)])
    return pd.DataFrame({
        "time": t, "u_kn": u / KN, "v": v, "w": np.zeros(n), "p_dps": p_dps, "q": np.zeros(n),
        "r_dps": r_dps, "x": x, "y": y, "z": np.full(n, 4.0), "roll_deg": phi_deg,
        "theta": np.zeros(n), "heading_deg": psi_deg % 360,
        "rudder_deg": rudder_deg * np.sign(np.sin(0.3 * t)), "delta2": np.zeros(n),
        "vn": vn, "ve": ve})


MAP = dict(columns={"t": "time", "u": "u_kn", "p": "p_dps", "r": "r_dps", "phi": "roll_deg",
                    "psi": "heading_deg", "delta1": "rudder_deg"},
           units={"u": "kn", "p": "deg/s", "r": "deg/s", "phi": "deg", "psi": "deg",
                  "delta1": "deg"}, min_rows=50)


def _write(tmp_path, frame, name="bad.csv") -> Path:
    logs = tmp_path / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    if name.endswith(".parquet"):
        frame.to_parquet(logs / name)
    else:
        frame.to_csv(logs / name, index=False)
    return logs


def _import(logs, **over):
    """Import with MAP and ``over`` (a mapping in ``over`` updates MAP's key by key)."""
    merged = dict(MAP)
    for key, value in over.items():
        merged[key] = {**MAP[key], **value} if isinstance(value, dict) and key in MAP else value
    return import_logs(logs, settings(**merged), "x")


def test_import_maps_columns_units_and_records_missing_dofs(tmp_path):
    logs = _write(tmp_path, _log(), "hzz_10_10.csv")
    ship = _log().drop(columns=["w", "q", "z", "theta", "delta2"])
    ship.to_parquet(logs / "turn_val_ship.parquet")
    manifest, tables, _ = _import(logs, fill={"z": 0.0, "theta": 0.0, "delta2": 0.0})
    hzz = tables["hzz_10_10"]
    assert hzz["u"].iloc[0] == pytest.approx(3.0 * KN)
    assert np.rad2deg(hzz["delta1"].abs().max()) == pytest.approx(10.0)
    assert np.rad2deg(hzz["psi"]).max() > 360 and np.abs(np.diff(hzz["psi"])).max() < 0.005
    info = {t.name: t for t in manifest.tests}
    assert info["hzz_10_10"].kind == "hzz" and info["hzz_10_10"].split == "train"
    assert info["turn_val_ship"].kind == "turning" and info["turn_val_ship"].split == "validation"
    assert info["turn_val_ship"].extra["dofs"] == ["u", "v", "p", "r"]
    assert manifest.dofs == ["u", "v", "p", "r"]  # DOFs common to all logs
    assert "w" not in tables["turn_val_ship"].columns
    assert manifest.sample_rate_hz == pytest.approx(10.0)
    # every signal check ran on the consistent log and found the units right
    checks = info["hzz_10_10"].extra["consistency"]
    assert set(checks) == {"psi~track", "phi~p", "psi~r", "track~speed"}
    assert all(abs(v - 1) < 0.05 for v in checks.values()), checks


@pytest.mark.parametrize("mutate, message", [
    (lambda f: f.drop(columns=["rudder_deg"]), r"missing required column.*rudder_deg"),
    (lambda f: f.assign(v=f["v"].where(f.index != 17)), r"'v'.*NaN/inf at row 17"),
    (lambda f: f.assign(time=f["time"].where(f.index != 30, f["time"].iloc[29])),
     r"'time' is duplicated at row 30.*if the stamps are rounded.*importer.time_step_s"),
    (lambda f: f.assign(time=f["time"].where(f.index != 40, 1.0)), r"'time' is decreasing at row 4[01]"),
    (lambda f: f.iloc[:20], r"only 20 rows.*min_rows = 50"),
    (lambda f: f.assign(v="x"), r"'v'.*not numeric at row 0"),
    (lambda f: f.drop(columns=["u_kn", "v", "w", "p_dps", "q", "r_dps"]),
     r"none of the velocity columns"),
])
def test_bad_logs_raise_clear_errors(tmp_path, mutate, message):
    logs = _write(tmp_path, mutate(_log()))
    with pytest.raises(DatasetError, match=message) as err:
        _import(logs)
    assert "bad.csv" in str(err.value)


def test_implausible_magnitude_names_column_and_unit(tmp_path):
    logs = _write(tmp_path, _log().assign(rudder_deg=20.0))
    with pytest.raises(DatasetError, match=r"'rudder_deg' \(delta1\) = 20 rad at row 0 is "
                                           r"implausible.*is the unit deg\? set importer.units.delta1"):
        _import(logs, units={"delta1": "rad"})


def test_irregular_sampling_is_resampled_with_a_warning_or_refused(tmp_path):
    frame = _log()
    frame.loc[100:, "time"] += 0.05  # one long step
    logs = _write(tmp_path, frame, "turn.csv")
    with pytest.warns(UserWarning, match="resampled to 10 Hz"):
        _, tables, notes = _import(logs)
    assert np.allclose(np.diff(tables["turn"]["t"]), 0.1)
    assert notes and "row 100" in notes[-1]
    with pytest.raises(DatasetError, match=r"irregular sampling at row 100.*importer.irregular"):
        _import(logs, irregular="refuse")


# ---- velocity frames -----------------------------------------------------------------------------

def test_earth_frame_velocities_are_rotated_to_body_u_v(tmp_path):
    body = _log()
    logs = _write(tmp_path, body.drop(columns=["u_kn", "v"]))
    manifest, tables, notes = _import(logs, columns={"u": None, "vn": "vn", "ve": "ve"},
                                      units={"u": None})
    out = tables["bad"]
    # the log's vn, ve come from the heading alone; the importer also undoes the 1.4 deg roll
    # (v cos(phi)), which the log did not apply: under 1e-4 of the 0.05 m/s sway
    np.testing.assert_allclose(out["u"], 3.0 * KN, atol=1e-9)
    np.testing.assert_allclose(out["v"], body["v"], atol=1e-4)
    assert "vn" not in out.columns and any("earth-frame velocity (vn, ve)" in n for n in notes)


def test_earth_frame_velocity_with_vd_gives_w(tmp_path):
    from auvid.vehicle.kinematics import Rzyx

    frame = _log()
    body = np.stack([frame["u_kn"] * KN, frame["v"], np.full(len(frame), 0.1)], axis=1)
    R = Rzyx(np.deg2rad(frame["roll_deg"]), 0.0, np.deg2rad(frame["heading_deg"]))
    vn, ve, vd = np.einsum("kij,kj->ki", R, body).T
    logs = _write(tmp_path, frame.drop(columns=["u_kn", "v", "w"]).assign(vn=vn, ve=ve, vd=vd))
    _, tables, _ = _import(logs, columns={"u": None, "vn": "vn", "ve": "ve", "vd": "vd"},
                           units={"u": None})
    for i, col in enumerate("uvw"):
        np.testing.assert_allclose(tables["bad"][col], body[:, i], atol=1e-9)


def test_speed_and_course_over_ground_are_rotated_to_body_u_v(tmp_path):
    body = _log()
    sog = np.hypot(body["vn"], body["ve"]) / KN
    cog = np.rad2deg(np.arctan2(body["ve"], body["vn"])) % 360
    logs = _write(tmp_path, body.drop(columns=["u_kn", "v", "vn", "ve"]).assign(SOG=sog, COG=cog))
    _, tables, notes = _import(logs, columns={"u": None, "sog": "SOG", "cog": "COG"},
                               units={"u": None, "sog": "knots", "cog": "degrees"})
    np.testing.assert_allclose(tables["bad"]["u"], 3.0 * KN, atol=1e-9)
    np.testing.assert_allclose(tables["bad"]["v"], body["v"], atol=1e-4)  # roll, as above
    assert any("(sog, cog)" in n for n in notes)


def test_earth_frame_velocities_declared_as_body_are_refused(tmp_path):
    frame = _log(n=400)
    logs = _write(tmp_path, frame.drop(columns=["u_kn", "v"]).rename(columns={"vn": "U", "ve": "V"}))
    with pytest.raises(DatasetError, match=r"columns 'U', 'V' \(u, v\) point along the course over "
                                           r"ground.*earth-frame velocities; map them as "
                                           r"importer.columns.vn: U and importer.columns.ve: V"):
        _import(logs, columns={"u": "U", "v": "V"}, units={"u": None})


@pytest.mark.parametrize("columns, message", [
    ({"vn": "vn", "ve": "ve"}, r"both body velocities \['u_kn', 'v'\] and \['vn', 've'\]"),
    ({"u": None, "vn": "vn"}, r"maps \['vn'\] but not \['ve'\]: vn and ve go together"),
    ({"u": None, "vn": "vn", "ve": "ve", "sog": "vn", "cog": "ve"}, r"both vn/ve/vd and sog/cog"),
    ({"u": None, "vn": "north", "ve": "ve"}, r"importer.columns.vn = 'north' is not a column"),
])
def test_velocity_source_errors(tmp_path, columns, message):
    drop = [] if "u" not in columns else ["u_kn", "v"]
    logs = _write(tmp_path, _log().drop(columns=drop))
    with pytest.raises(DatasetError, match=message):
        _import(logs, columns=columns, units={"u": None})


def test_earth_velocities_need_the_heading(tmp_path):
    logs = _write(tmp_path, _log().drop(columns=["u_kn", "v", "heading_deg"]))
    with pytest.raises(DatasetError, match=r"earth frame; the heading 'heading_deg' \(psi\) is needed"):
        _import(logs, columns={"u": None, "vn": "vn", "ve": "ve"}, units={"u": None})


# ---- units: conversions and the signal-based checks ----------------------------------------------

def test_deg_per_minute_and_other_units_convert(tmp_path):
    frame = _log().assign(r_dpm=lambda f: f["r_dps"] * 60, time_ms=lambda f: f["time"] * 1000,
                          u_kmh=lambda f: f["u_kn"] * KN * 3.6, x_ft=lambda f: f["x"] / 0.3048,
                          y_ft=lambda f: f["y"] / 0.3048)
    logs = _write(tmp_path, frame)
    _, tables, _ = _import(logs, columns={"r": "r_dpm", "t": "time_ms", "u": "u_kmh", "x": "x_ft",
                                          "y": "y_ft"},
                           units={"r": "deg/min", "t": "ms", "u": "km/h", "x": "ft", "y": "ft"})
    _, ref, _ = _import(_write(tmp_path / "ref", _log()))
    for col in ("t", "u", "r", "x", "y"):
        np.testing.assert_allclose(tables["bad"][col], ref["bad"][col], atol=1e-9)


@pytest.mark.parametrize("change, message", [
    # rate of turn in deg/min declared deg/s: psi is settled by the track, so r is named
    (dict(frame=lambda f: f.assign(r_dps=f["r_dps"] * 60)),
     r"'heading_deg' \(psi, declared deg\) changes 0.0167 times as much as the integral of 'r_dps' "
     r"\(r, declared deg/s\).*is r in deg/min\? set importer.units.r: deg/min"),
    # forgotten deg on the yaw rate (declared rad/s)
    (dict(units={"r": None}),
     r"changes 0.0175 times.*'r_dps' \(r, declared rad/s\).*is r in deg/s\? "
     r"set importer.units.r: deg/s"),
    # forgotten deg on the roll rate
    (dict(units={"p": "rad/s"}), r"'roll_deg' \(phi, declared deg\).*'p_dps' \(p, declared rad/s\)"
                                 r".*is phi in rad, or p in deg/s\?"),
    # forgotten deg on the roll angle (its rate declared right)
    (dict(units={"phi": None}), r"'roll_deg' \(phi, declared rad\) changes 57.\d times as much as "
                                r"the integral of 'p_dps'.*is phi in deg, or p in rad/s\?"),
    # forgotten deg on a continuous heading: the track's course says so, whatever r says
    (dict(frame=lambda f: f.assign(heading_deg=np.unwrap(f["heading_deg"], period=360)),
          units={"psi": "rad"}),
     r"'heading_deg' \(psi, declared rad\) turns [56]\d.\d times as much as the course over ground.*"
     r"is psi in deg\? set importer.units.psi: deg"),
    # forgotten deg on a heading logged in [0, 360): it jumps by 360 "rad"
    (dict(units={"psi": "rad"}), r"'heading_deg' \(psi, declared rad\) jumps from 359.* at row \d+: "
                                 r"a heading wrapped in degrees; set importer.units.psi: deg"),
    # speed in knots declared m/s
    (dict(units={"u": None}), r"'x' \(x, declared m\) travels 0.51[45] times as much as the integral "
                              r"of the speed from 'u_kn'.*is u in kn\? set importer.units.u: kn"),
    # yaw rate logged with the opposite sign
    (dict(frame=lambda f: f.assign(r_dps=-f["r_dps"])),
     r"changes -1 times.*opposite signs; flip one with a '-' before its unit, e.g. "
     r"importer.units.psi: -deg"),
])
def test_units_the_signals_contradict_are_named(tmp_path, change, message):
    frame = change.get("frame", lambda f: f)(_log())
    logs = _write(tmp_path, frame)
    with pytest.raises(DatasetError, match=message) as err:
        _import(logs, units=change.get("units", {}))
    assert "bad.csv" in str(err.value)


def test_a_flipped_sign_unit_fixes_an_opposite_rate(tmp_path):
    logs = _write(tmp_path, _log().assign(r_dps=lambda f: -f["r_dps"]))
    _, tables, _ = _import(logs, units={"r": "-deg/s"})
    _, ref, _ = _import(_write(tmp_path / "ref", _log()))
    np.testing.assert_allclose(tables["bad"]["r"], ref["bad"]["r"], atol=1e-12)


def test_consistency_checks_can_be_switched_off(tmp_path):
    logs = _write(tmp_path, _log())
    manifest, _, _ = _import(logs, units={"u": None}, consistency={"enabled": False})
    assert manifest.tests[0].extra["consistency"] == {}


# ---- time ----------------------------------------------------------------------------------------

def test_rounded_time_stamps_are_rebuilt_from_the_step(tmp_path):
    frame = _log(n=300, dt=0.135)
    frame["time"] = [float(f"{t:.2g}") for t in frame["time"]]  # 2 significant digits: repeats
    logs = _write(tmp_path, frame)
    with pytest.raises(DatasetError, match=r"'time' is duplicated.*importer.time_step_s"):
        _import(logs)
    _, tables, notes = _import(logs, time_step_s=0.135)
    np.testing.assert_allclose(np.diff(tables["bad"]["t"]), 0.135)
    assert any("time rebuilt as row x importer.time_step_s = 0.135 s" in n for n in notes)
    with pytest.raises(DatasetError, match=r"importer.time_step_s = 0.1 s disagrees with column "
                                           r"'time' at row \d+ .*the step is wrong or rows are missing"):
        _import(logs, time_step_s=0.1)


def test_a_log_without_time_gets_it_from_the_step(tmp_path):
    logs = _write(tmp_path, _log().drop(columns=["time"]))
    with pytest.raises(DatasetError, match=r"missing required column 'time'.*importer.time_step_s"):
        _import(logs)
    _, tables, _ = _import(logs, time_step_s=0.1)
    assert tables["bad"]["t"].iloc[-1] == pytest.approx(19.9)


# ---- files and settings --------------------------------------------------------------------------

def test_whitespace_text_logs_without_header(tmp_path):
    frame = _log()
    logs = tmp_path / "logs"
    logs.mkdir()
    body = frame.to_csv(sep="\t", header=False, index=False)
    (logs / "run_1.dat").write_text("Institute\nZig-zag 10/10\n\n" + body)
    (logs / "notes.txt").write_text("not a log")
    _, tables, _ = _import(logs, pattern="*.dat", text={"skip_rows": 3, "names": list(frame.columns)})
    assert len(tables["run_1"]) == len(frame)


@pytest.mark.parametrize("over, message", [
    (dict(units={"r": "furlong/s"}), r"importer: units.r = 'furlong/s': not one of"),
    (dict(columns={"speed": "s"}), r"importer: columns: unknown column\(s\) \['speed'\]"),
    (dict(fill={"w": 0.0}), r"importer: fill.w: velocities and time are never filled"),
    (dict(irregular="drop"), r"importer.irregular='drop': Input should be 'resample' or 'refuse'"),
    (dict(time_step_s=-1), r"importer.time_step_s=-1: Input should be greater than 0"),
    (dict(colums={}), r"importer.colums: unknown key \(known: input_dir, "),
])
def test_bad_settings_name_the_key(over, message):
    with pytest.raises(SettingsError, match=message):
        settings(**over)


def test_cli_import_writes_dataset_or_nothing(study_dir, capsys):
    logs = study_dir / "data" / "logs"
    logs.mkdir(parents=True)
    _log().to_csv(logs / "hzz_a.csv", index=False)
    # a user's importer option next to the default (the documented way to describe their logs)
    (study_dir / "conf" / "importer" / "mylogs.yaml").write_text(
        "defaults: [default, _self_]\n"
        "columns: {t: time, u: u_kn, p: p_dps, r: r_dps, phi: roll_deg, psi: heading_deg, "
        "delta1: rudder_deg}\n"
        "units: {u: kn, p: deg/s, r: deg/s, phi: deg, psi: deg, delta1: deg}\nmin_rows: 50\n"
        "figures: false\n")
    overrides = ["importer=mylogs"]
    assert main(["import", *overrides]) == 0
    manifest, tables = read_dataset(study_dir / "data" / "imported")
    assert manifest.source == "import" and list(tables) == ["hzz_a"]
    # a second, broken log: exit 1, one clear line, and the earlier dataset is untouched
    _log().drop(columns=["time"]).to_csv(logs / "hzz_b.csv", index=False)
    before = (study_dir / "data" / "imported" / "manifest.json").read_text()
    assert main(["import", *overrides]) == 1
    err = capsys.readouterr().err
    assert "hzz_b.csv" in err and "time" in err
    assert (study_dir / "data" / "imported" / "manifest.json").read_text() == before


def test_cli_overrides_importer_columns_and_units(study_dir):
    logs = study_dir / "data" / "logs"
    logs.mkdir(parents=True)
    _log().to_csv(logs / "hzz_a.csv", index=False)
    args = ["import", "importer.figures=false", "importer.min_rows=50",
            "importer.columns={t: time, u: u_kn, p: p_dps, r: r_dps, phi: roll_deg}",
            "importer.columns.psi=heading_deg", "importer.columns.delta1=rudder_deg",
            "importer.units={u: kn, p: deg/s, r: deg/s, phi: deg}", "importer.units.psi=deg",
            "importer.units.delta1=deg"]
    assert main(args) == 0
    manifest, tables = read_dataset(study_dir / "data" / "imported")
    assert tables["hzz_a"]["u"].iloc[0] == pytest.approx(3.0 * KN)


def test_help_says_import_writes_data_imported():
    line = next(s for s in usage().splitlines() if s.strip().startswith("import "))
    assert "data/imported" in line and "data/raw" not in line
