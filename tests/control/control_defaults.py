"""Guidance and autopilot for the library tests: the default LOS and PID gains of
conf/follow/default.yaml (read from it, not copied), fins limited to 20 deg and 30 deg/s, and
positive actuator signs (a test's own choices; the stage takes them from the vehicle and probes
the signs on the physics plant)."""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np

from auvid.control.following import Autopilot
from auvid.control.los import LOSParams
from auvid.control.pid import FinLimits
from auvid.control.settings import FollowSettings


@cache
def follow_defaults() -> FollowSettings:
    from auvid.config import compose
    from auvid.settings import from_section

    return from_section(FollowSettings, compose().follow, "follow")


def los(**changes) -> LOSParams:
    return dataclasses.replace(follow_defaults().los, **changes)


def autopilot(**changes) -> Autopilot:
    s = follow_defaults().autopilot
    base = dict(heading=s.heading, pitch=s.pitch,
                fins=FinLimits(np.deg2rad(20.0), np.deg2rad(30.0)), heading_sign=1.0,
                pitch_sign=1.0, anti_windup=s.anti_windup, tracking_time_s=s.tracking_time_s)
    return Autopilot(**(base | changes))
