"""Typed settings of path following: ``conf/follow/`` (the ``follow`` stage).

Built by the stage with ``auvid.settings.from_section(FollowSettings, cfg.follow, "follow")``; no
defaults here for keys ``conf/`` sets. The guidance parameters are ``auvid.control.los.LOSParams``
and the gains ``auvid.control.pid.PIDGains`` themselves. Import-light: numpy only.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from auvid.control.los import LOSParams
from auvid.control.pid import ANTI_WINDUP, PIDGains
from auvid.settings import Count, Float, Int, NonNegativeFloat, settings

PLANTS = ("learned", "physics")
GUIDANCE = {"los": False, "ilos": True}  # guidance variant -> integral LOS on

GuidanceName = Literal["los", "ilos"]


@settings
class GuidanceSettings:
    """Guidance variants each plant sails; ``compare``: the ``compare_methods`` plants."""

    learned: tuple[GuidanceName, ...]
    physics: tuple[GuidanceName, ...]
    compare: tuple[GuidanceName, ...]


@settings
class CurrentSettings:
    speeds_kn: Annotated[tuple[NonNegativeFloat, ...], Field(min_length=1)]
    direction_deg: Float
    convention: Literal["from", "towards"]

    @property
    def from_deg(self) -> float:
        """The direction the current comes from (deg), whatever the convention."""
        return (self.direction_deg if self.convention == "from"
                else (self.direction_deg + 180.0) % 360.0)


@settings
class AutopilotSettings:
    heading: PIDGains
    pitch: PIDGains
    anti_windup: Literal[ANTI_WINDUP]
    tracking_time_s: Float | None
    signs: Literal["auto"] | tuple[Float, Float]
    max_deg: Float | None
    rate_limit_deg_s: Float | None


@settings
class InitialSettings:
    velocity_ratio: tuple[Float, Float, Float] | None
    heading_deg: Float | None


@settings
class FollowSettings:
    """``conf/follow/``: which plants sail the route with which guidance, through which currents."""

    enabled: bool  # false: the stage writes placeholders and the report says it did not run
    plants: Annotated[tuple[Literal[PLANTS], ...], Field(min_length=1)]
    require_learned: bool
    learned_method: str
    compare_methods: tuple[str, ...]
    seeds: tuple[Int, ...] | None
    guidance: GuidanceSettings
    currents: CurrentSettings
    los: LOSParams
    autopilot: AutopilotSettings
    initial: InitialSettings
    num_threads: Count
    max_step_s: Float | None
    propeller_rps: Float | None
    time_limit_s: Float | None
    time_limit_factor: Float
    feasibility: Literal["flag", "error"]
    turning_radius_m: Float | None
    depth_limits_m: tuple[Float, Float]
    glide_hold_s: Float | None
    save_every: Count

    def check(self) -> None:
        keys = list(self.plants) + (["compare"] if self.compare_methods and "learned" in self.plants
                                    else [])
        for key in keys:
            if not getattr(self.guidance, key):
                raise ValueError(f"follow.guidance.{key} must be a non-empty subset of "
                                 f"{list(GUIDANCE)}, got []")
        if self.learned_method in self.compare_methods:
            raise ValueError(f"follow.compare_methods {list(self.compare_methods)} repeats "
                             f"follow.learned_method {self.learned_method!r}")

    def guidance_of(self, plant: str) -> tuple[str, ...]:
        """Guidance variants ``plant`` sails: ``guidance.<plant>``; ``learned-<method>`` plants
        (``compare_methods``) sail ``guidance.compare``."""
        return getattr(self.guidance, "compare" if plant.startswith("learned-") else plant)
