"""Typed settings of the manoeuvring campaign: ``conf/maneuvers/`` and ``conf/simulate/``.

Built by the stages with ``auvid.settings.from_section`` (no defaults here: ``conf/`` is the one
home of every value). ``CampaignSettings`` is what the simulator needs of both sections together.
Import-light: numpy only (through ``auvid.vehicle.maneuvers``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import Field

from auvid.settings import Float, Int, NonNegativeFloat, PositiveFloat, settings
from auvid.vehicle.maneuvers import KNOT, ManeuverSpec, time_scale


@settings
class FullScale:
    length_m: PositiveFloat
    speed_kn: PositiveFloat


@settings
class ManeuversSettings:
    """``conf/maneuvers/``: the tests (``tests`` + ``extra_tests``) and how their time scales."""

    full_scale: FullScale
    time_scaling: Literal["body_lengths", "froude", "absolute"]
    sample_rate_hz: PositiveFloat
    tests: tuple[dict[str, Any], ...]
    extra_tests: tuple[dict[str, Any], ...]

    def check(self) -> None:
        self.specs()

    def specs(self) -> list[ManeuverSpec]:
        """Every test, validated: ``tests`` then ``extra_tests`` (appended)."""
        specs = [ManeuverSpec.from_config(item, i, key) for key in ("tests", "extra_tests")
                 for i, item in enumerate(getattr(self, key))]
        if not specs:
            raise ValueError("maneuvers.tests is empty: list the tests to simulate")
        return specs


@settings
class NoiseSettings:
    """Sensor noise of the simulated measurements: white std + first-order Gauss-Markov drift."""

    enabled: bool
    colored_tau_s: Float
    white_std: dict[str, Float]
    colored_std: dict[str, Float]


@settings
class SimulateSettings:
    """``conf/simulate/``: integration, run lengths, noise and outputs of ``auvid simulate``."""

    enabled: bool  # false: the stage writes placeholders and the report says it did not run
    max_step_s: PositiveFloat
    approach_s: NonNegativeFloat
    initial_depth_m: Float
    settle_s: Float
    min_reversals: Annotated[Int, Field(ge=3)]  # the period needs 3 executes
    min_heading_change_deg: Float
    max_duration_s: PositiveFloat
    noise: NoiseSettings
    figures: bool
    csv_export: bool
    metrics_file: str


@dataclass(frozen=True)
class CampaignSettings:
    """What the simulator takes: sampling and time scaling (maneuvers) and the integration and
    run-length rules (simulate)."""

    sample_rate_hz: float
    time_scaling: str
    full_length_m: float
    full_speed_kn: float
    max_step_s: float
    approach_s: float
    initial_depth_m: float
    min_reversals: int
    min_heading_change_deg: float
    max_duration_s: float
    settle_s: float

    def __post_init__(self) -> None:  # the two sections' own ranges are checked on their fields
        if not self.max_step_s <= 1.0 / self.sample_rate_hz + 1e-12:
            raise ValueError(f"simulate.max_step_s = {self.max_step_s} must be in (0, 1/sample_rate]")

    @classmethod
    def of(cls, maneuvers: ManeuversSettings, simulate: SimulateSettings) -> CampaignSettings:
        return cls(sample_rate_hz=float(maneuvers.sample_rate_hz),
                   time_scaling=maneuvers.time_scaling,
                   full_length_m=maneuvers.full_scale.length_m,
                   full_speed_kn=maneuvers.full_scale.speed_kn,
                   max_step_s=simulate.max_step_s, approach_s=simulate.approach_s,
                   initial_depth_m=simulate.initial_depth_m, min_reversals=simulate.min_reversals,
                   min_heading_change_deg=simulate.min_heading_change_deg,
                   max_duration_s=simulate.max_duration_s, settle_s=simulate.settle_s)

    def time_scale(self, params) -> float:
        """Model time / full-scale time for the vehicle ``params`` (``maneuvers.time_scaling``)."""
        return time_scale(self.time_scaling, params.length_m, params.cruise_speed_mps,
                          self.full_length_m, self.full_speed_kn * KNOT)
