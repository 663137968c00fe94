"""The vessel description (conf/vehicle/): a typed Vessel per file, the model family, and clear
errors for unknown mass properties, keys of the other family and what a family needs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from auvid.settings import SCHEMAS, SettingsError, from_section, schema_class
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.vessel import Vessel

REPO = Path(__file__).resolve().parents[2]


def load(name: str) -> dict:
    return yaml.safe_load((REPO / "conf" / "vehicle" / f"{name}.yaml").read_text())


def test_every_vehicle_file_is_a_valid_vessel():
    assert schema_class(SCHEMAS["vehicle"]) is Vessel
    remus = from_section(Vessel, load("remus100"), "vehicle")
    ship = from_section(Vessel, load("kvlcc2"), "vehicle")
    assert remus.family == "fossen6dof" and remus.unknown_mass_properties() == []
    assert ship.family == "maneuvering" and set(ship.maneuvering.terms) == {"u", "v", "p", "r"}
    # the ship's fit needs no mass properties, so the unknown ones may stay null
    assert ship.unknown_mass_properties() == ["r_g_m", "inertia_kgm2.Ixx", "inertia_kgm2.Iyy"]


def test_composed_study_config_carries_the_family(study_dir):
    from auvid.config import compose

    assert compose([]).vehicle.family == "fossen6dof"
    cfg = compose(["vehicle=kvlcc2"])
    assert from_section(Vessel, cfg.vehicle, "vehicle").family == "maneuvering"


@pytest.mark.parametrize("name, change, message", [
    ("remus100", {"mass_kg": None}, r"vehicle: mass properties unknown \(mass_kg\): the fossen6dof "
     r"family .* needs mass_kg, inertia_kgm2.Ixx/Iyy/Izz and r_g_m; give them, or describe the "
     r"vessel with family: maneuvering"),
    ("remus100", {"inertia_kgm2": {"Ixx": 0.177, "Iyy": None, "Izz": 3.45}},
     r"mass properties unknown \(inertia_kgm2.Iyy\)"),
    ("remus100", {"beam_m": 0.2}, r"vehicle: beam_m: not used by family fossen6dof"),
    ("remus100", {"mass_kg": -1.0}, r"vehicle.mass_kg=-1.0: Input should be greater than 0"),
    ("remus100", {"diameter_m": 0}, r"vehicle.diameter_m=0: Input should be greater than 0"),
    ("kvlcc2", {"inertia_kgm2": {"Izz": -1.0}},
     r"vehicle.inertia_kgm2.Izz=-1.0: Input should be greater than 0"),
    ("remus100", {"family": "tank"}, r"vehicle.family='tank': Input should be 'fossen6dof' or 'maneuvering'"),
    ("kvlcc2", {"fins": {"Yuudr": 1.0}}, r"vehicle: fins: not used by family maneuvering"),
    ("kvlcc2", {"maneuvering": None}, r"vehicle: family maneuvering needs maneuvering"),
    ("kvlcc2", {"length_m": 0}, r"vehicle.length_m=0: Input should be greater than 0"),
    ("kvlcc2", {"mass": 1.0}, r"vehicle.mass: unknown key \(known: name, family, "),
    ("kvlcc2", {"maneuvering": {"terms": {"x": ["1"]}, "ridge": 0.0, "derivative_halfwidth": 1,
                                "min_speed_mps": 0.5}},
     r"vehicle.maneuvering.terms: key 'x': Input should be 'u', 'v', 'w', 'p', 'q' or 'r'"),
])
def test_bad_vessels_name_what_to_give(name, change, message):
    data = {**load(name), **change}
    with pytest.raises(SettingsError, match=message):
        from_section(Vessel, data, "vehicle")


def test_the_fossen_simulator_is_the_checked_vessel_of_family_fossen6dof():
    with pytest.raises(ValueError, match=r"vehicle 'kvlcc2' has family 'maneuvering': the Fossen "
                                         r"6-DOF simulator and its baseline need .*family: fossen6dof"):
        VehicleParams.from_section(load("kvlcc2"))
    remus = from_section(Vessel, load("remus100"), "vehicle")
    params = VehicleParams.from_vessel(remus)
    assert isinstance(params, Vessel) and VehicleParams.load(REPO / "conf/vehicle/remus100.yaml") == params
    assert {f: getattr(params, f) for f in remus.__dataclass_fields__} == vars(remus)


def test_simulating_a_ship_described_for_identification_fails_in_one_line(study_dir, capsys):
    from auvid.cli import main

    assert main(["simulate", "vehicle=kvlcc2"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "family 'maneuvering'" in err[0]
