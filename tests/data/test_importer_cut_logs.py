"""`auvid import` on logs that are too short or cut off in their last row (issue 33, item 5): a log
with fewer rows than importer.min_rows is refused before any other check, a last row cut off
mid-row is dropped with a note (or refused with importer.truncated_last_row: error), and a refused
import leaves an earlier data/imported as it was. The example data are the 4-DOF CI logs."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import pandas as pd
import pytest
import yaml

from auvid.cli import main
from auvid.data.importer import ImportSettings
from auvid.data.schema import read_dataset
from auvid.settings import SettingsError, from_section

LOGS = Path(__file__).resolve().parent / "fourdof_logs"
ARGS = ["import", "importer=fourdof_sim", "importer.input_dir=data/logs", "importer.figures=false"]
GOOD = "hzz_20_20.csv"
CUT = "turn_15.csv"  # its last line ends ...,359.383,15,674.383 (rpm is the last column)


def _lines(name: str) -> list[str]:
    return (LOGS / name).read_text().splitlines(keepends=True)


def _imported(study_dir: Path) -> dict[str, bytes]:
    folder = study_dir / "data" / "imported"
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def imported(study_dir):
    """A study with one good log imported into data/imported (by the stage's calls, without the
    CLI's tracking start-up); returns (study_dir, the folder's bytes)."""
    from auvid.config import compose
    from auvid.data.importer import import_logs
    from auvid.data.schema import write_dataset

    logs = study_dir / "data" / "logs"
    logs.mkdir(parents=True)
    shutil.copy(LOGS / GOOD, logs / GOOD)
    settings = from_section(ImportSettings, compose(ARGS[1:]).importer, "importer")
    write_dataset(Path(settings.output_dir), *import_logs(logs, settings, settings.vehicle)[:2])
    return study_dir, _imported(study_dir)


def _error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("auvid import: error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# ---- too few rows --------------------------------------------------------------------------------

@pytest.mark.parametrize("rows, defect", [
    (0, None),  # a header and nothing else (an IndexError in check_consistency before)
    (5, "text"),  # and text in a numeric column: the length is judged first
    (99, "missing"),  # one short of min_rows = 100, and a required column missing
])
def test_a_log_with_too_few_rows_is_refused_first_and_leaves_data_imported(imported, capsys,
                                                                            rows, defect):
    study_dir, before = imported
    frame = pd.read_csv(LOGS / GOOD).iloc[:rows]
    if defect == "text":
        frame["surge_kn"] = frame["surge_kn"].astype(object)
        frame.loc[2, "surge_kn"] = "n/a"
    elif defect == "missing":
        frame = frame.drop(columns=["rudder_deg"])
    frame.to_csv(study_dir / "data" / "logs" / "hzz_short.csv", index=False)
    capsys.readouterr()
    assert main(ARGS) == 1
    line = _error_line(capsys.readouterr().err)
    assert "data/logs/hzz_short.csv: only " in line
    assert f"only {rows} rows (header excluded), fewer than the importer.min_rows = 100 needed" in line
    assert _imported(study_dir) == before


def test_dropping_a_cut_off_row_cannot_take_a_log_below_min_rows(imported, capsys):
    study_dir, before = imported
    lines = _lines(GOOD)[:101]  # the header and 100 rows, the last cut to 3 fields
    lines[-1] = ",".join(lines[-1].split(",")[:3])
    (study_dir / "data" / "logs" / "hzz_cut.csv").write_text("".join(lines))
    capsys.readouterr()
    assert main(ARGS) == 1
    line = _error_line(capsys.readouterr().err)
    assert ("hzz_cut.csv: only 99 rows (header excluded, its cut-off last row dropped), fewer than "
            "the importer.min_rows = 100 needed") in line
    assert _imported(study_dir) == before


# ---- a last row cut off --------------------------------------------------------------------------

def _cut(last: str, how: str) -> str:
    fields = last.rstrip("\n").split(",")
    if how == "value":  # 674.383 -> 6
        return ",".join(fields[:-1] + [fields[-1][:1]])
    if how == "fields":  # three of the eleven fields
        return ",".join(fields[:3])
    if how == "sign":  # ends in the '-' of a negative value
        k = next(i for i, f in enumerate(fields) if f.startswith("-"))
        return ",".join(fields[:k] + ["-"])
    if how == "empty":  # the last field's value gone, its separator written
        return ",".join(fields[:-1] + [""])
    raise AssertionError(how)


@pytest.mark.parametrize("how, reason", [
    ("value", "cut off: column 'rpm' reads '6' after 674.383: shorter than in the 10 rows before "
              "it, and a step of -668.383 where the column's other steps lie within 0 of 0"),
    ("fields", "cut off: 3 fields where the rows before it have 11"),
    ("sign", "cut off: 5 fields where the rows before it have 11"),  # '-' in yaw_rate_dps: 'not numeric' before
    ("empty", "cut off: column 'rpm' reads '' after 674.383: shorter than in the 10 rows before "
              "it, and no number"),
])
def test_a_cut_off_last_row_is_dropped_with_a_note(imported, capsys, how, reason):
    study_dir, _ = imported
    lines = _lines(CUT)
    row = len(lines) - 2  # 0-based data row of the last line
    logs = study_dir / "data" / "logs"
    (logs / CUT).write_text("".join(lines[:-1]) + _cut(lines[-1], how))
    capsys.readouterr()
    assert main(ARGS) == 0
    out = capsys.readouterr().out
    note = next(line for line in out.splitlines() if "dropped the last row" in line)
    assert note.startswith("[import] ") and f"data/logs/{CUT}: dropped the last row (row {row}), " \
                                                 f"{reason}" in note
    assert note.endswith("(importer.truncated_last_row: error refuses such a log)")
    manifest, tables = read_dataset(study_dir / "data" / "imported")
    assert [n for n in manifest.extra["notes"] if "dropped" in n] == [note.removeprefix("[import] ")]
    info = {t.name: t for t in manifest.tests}
    assert info["turn_15"].rows == len(tables["turn_15"]) == row
    assert info["hzz_20_20"].rows == len(_lines(GOOD)) - 1  # the intact log keeps every row
    # the row is gone and nothing else changed: the same table as the log without its last line
    (logs / CUT).write_text("".join(lines[:-1]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an intact log: no note, no warning
        assert main(ARGS) == 0
    assert "dropped" not in capsys.readouterr().out
    manifest_ref, ref = read_dataset(study_dir / "data" / "imported")
    pd.testing.assert_frame_equal(tables["turn_15"], ref["turn_15"], check_exact=True)
    assert manifest_ref.extra["notes"] == []


def test_a_cut_off_last_row_in_a_headerless_whitespace_log(imported, capsys):
    study_dir, _ = imported
    names = list(pd.read_csv(LOGS / CUT, nrows=0).columns)
    body = pd.read_csv(LOGS / CUT).to_csv(sep=" ", header=False, index=False).splitlines()
    body[-1] = body[-1].rsplit(" ", 1)[0] + " 6"  # rpm 674.383 -> 6
    (study_dir / "data" / "logs" / "turn_15.dat").write_text("Title\n\n" + "\n".join(body))
    capsys.readouterr()
    assert main([*ARGS, "importer.pattern=*.dat", "importer.text.skip_rows=2",
                 f"importer.text.names=[{','.join(names)}]"]) == 0
    assert f"turn_15.dat: dropped the last row (row {len(body) - 1}), cut off: column 'rpm' reads " \
           "'6' after 674.383" in capsys.readouterr().out
    _, tables = read_dataset(study_dir / "data" / "imported")
    assert list(tables) == ["turn_15"] and len(tables["turn_15"]) == len(body) - 1


def test_a_cut_off_last_row_is_refused_by_the_setting(imported, capsys):
    study_dir, before = imported
    lines = _lines(CUT)
    (study_dir / "data" / "logs" / CUT).write_text("".join(lines[:-1]) + _cut(lines[-1], "value"))
    capsys.readouterr()
    assert main([*ARGS, "importer.truncated_last_row=error"]) == 1
    line = _error_line(capsys.readouterr().err)
    assert (f"data/logs/{CUT}: the last row (row {len(lines) - 2}) is cut off, column 'rpm' reads "
            "'6' after 674.383: shorter than in the 10 rows before it, and a step of -668.383 where "
            "the column's other steps lie within 0 of 0; repair the file or set "
            "importer.truncated_last_row: drop") in line
    assert _imported(study_dir) == before


def test_truncated_last_row_setting_is_checked():
    default = yaml.safe_load((LOGS.parents[2] / "conf" / "importer" / "default.yaml").read_text())
    assert default["truncated_last_row"] == "drop"
    with pytest.raises(SettingsError, match=r"importer.truncated_last_row='skip': Input "
                                            r"should be 'drop' or 'error'"):
        from_section(ImportSettings, {**default, "truncated_last_row": "skip"}, "importer")
