from __future__ import annotations

import pytest

from auvid.vehicle.params import VehicleParams


@pytest.fixture(scope="session")
def remus(repo_root) -> VehicleParams:
    return VehicleParams.load(repo_root / "conf" / "vehicle" / "remus100.yaml")
