"""`auvid import`: unit/column mapping, missing DOFs, and every bad-input error names file/column/row."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvid.cli import main
from auvid.data.importer import ImportSettings, import_logs
from auvid.data.schema import DatasetError, read_dataset


def _log(n=200, dt=0.1, rudder_deg=10.0):
    t = np.arange(n) * dt
    return pd.DataFrame({
        "time": t, "u_kn": np.full(n, 3.0), "v": 0.01 * np.sin(t), "w": np.zeros(n),
        "p": np.zeros(n), "q": np.zeros(n), "r_dps": 5 * np.sin(0.3 * t),
        "x": 1.5 * t, "y": np.zeros(n), "z": np.full(n, 4.0), "phi": np.zeros(n),
        "theta": np.zeros(n), "heading_deg": (350 + 10 * t) % 360,
        "rudder_deg": rudder_deg * np.sign(np.sin(0.3 * t)), "delta2": np.zeros(n)})


SETTINGS = dict(columns={"t": "time", "u": "u_kn", "r": "r_dps", "psi": "heading_deg",
                         "delta1": "rudder_deg"},
                units={"u": "kn", "r": "deg/s", "psi": "deg", "delta1": "deg"}, min_rows=50)


def test_import_maps_columns_units_and_records_missing_dofs(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _log().to_csv(logs / "hzz_10_10.csv", index=False)
    ship = _log().drop(columns=["w", "q", "z", "theta", "delta2"])
    ship.to_parquet(logs / "turn_val_ship.parquet")
    settings = ImportSettings(**SETTINGS, fill={"z": 0.0, "theta": 0.0, "delta2": 0.0})
    manifest, tables, _ = import_logs(logs, settings, "boat")
    hzz = tables["hzz_10_10"]
    assert hzz["u"].iloc[0] == pytest.approx(3.0 * 0.514444)
    assert np.rad2deg(hzz["delta1"].abs().max()) == pytest.approx(10.0)
    assert np.all(np.diff(hzz["psi"]) > 0)  # heading unwrapped across 360 -> 0
    info = {t.name: t for t in manifest.tests}
    assert info["hzz_10_10"].kind == "hzz" and info["hzz_10_10"].split == "train"
    assert info["turn_val_ship"].kind == "turning" and info["turn_val_ship"].split == "validation"
    assert info["turn_val_ship"].extra["dofs"] == ["u", "v", "p", "r"]
    assert manifest.dofs == ["u", "v", "p", "r"]  # DOFs common to all logs
    assert "w" not in tables["turn_val_ship"].columns
    assert manifest.sample_rate_hz == pytest.approx(10.0)


@pytest.mark.parametrize("mutate, message", [
    (lambda f: f.drop(columns=["rudder_deg"]), r"missing required column.*rudder_deg"),
    (lambda f: f.assign(v=f["v"].where(f.index != 17)), r"'v'.*NaN/inf at row 17"),
    (lambda f: f.assign(time=f["time"].where(f.index != 30, f["time"].iloc[29])),
     r"'time' is duplicated at row 30"),
    (lambda f: f.assign(time=f["time"].where(f.index != 40, 1.0)), r"'time' is decreasing at row 4[01]"),
    (lambda f: f.iloc[:20], r"only 20 rows.*min_rows = 50"),
    (lambda f: f.assign(rudder_deg=f["rudder_deg"] * 0 + 20.0), r"'rudder_deg'.*= 20 rad at row 0.*deg"),
    (lambda f: f.assign(v="x"), r"'v'.*not numeric at row 0"),
])
def test_bad_logs_raise_clear_errors(tmp_path, mutate, message):
    logs = tmp_path / "logs"
    logs.mkdir()
    settings = dict(SETTINGS)
    if "rad" in message:
        settings["units"] = {**SETTINGS["units"], "delta1": "rad"}
    mutate(_log()).to_csv(logs / "bad.csv", index=False)
    with pytest.raises(DatasetError, match=message) as err:
        import_logs(logs, ImportSettings(**settings), "x")
    assert "bad.csv" in str(err.value)


def test_irregular_sampling_is_resampled_with_a_warning_or_refused(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    frame = _log()
    frame.loc[100:, "time"] += 0.05  # one long step
    frame.to_csv(logs / "turn.csv", index=False)
    with pytest.warns(UserWarning, match="resampled to 10 Hz"):
        _, tables, notes = import_logs(logs, ImportSettings(**SETTINGS), "x")
    assert np.allclose(np.diff(tables["turn"]["t"]), 0.1)
    assert notes and "row 100" in notes[0]
    with pytest.raises(DatasetError, match=r"irregular sampling at row 100"):
        import_logs(logs, ImportSettings(**SETTINGS, irregular="refuse"), "x")


def test_cli_import_writes_dataset_or_nothing(study_dir, capsys):
    logs = study_dir / "data" / "logs"
    logs.mkdir(parents=True)
    _log().to_csv(logs / "hzz_a.csv", index=False)
    # a user's importer option next to the default (the documented way to describe their logs)
    (study_dir / "conf" / "importer" / "mylogs.yaml").write_text(
        "defaults: [default, _self_]\n"
        "columns: {t: time, u: u_kn, r: r_dps, psi: heading_deg, delta1: rudder_deg}\n"
        "units: {u: kn, r: deg/s, psi: deg, delta1: deg}\nmin_rows: 50\nfigures: false\n")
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
