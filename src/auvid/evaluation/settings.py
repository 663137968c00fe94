"""Typed settings of the evaluate stage (``conf/evaluate/``). Import-light."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from auvid.settings import Count, settings

REFERENCES = ("denoised", "truth")
MODES = ("one-step", "free-running")


@settings
class EvaluateSettings:
    methods: tuple[str, ...]
    references: Annotated[tuple[Literal[REFERENCES], ...], Field(min_length=1)]
    modes: Annotated[tuple[Literal[MODES], ...], Field(min_length=1)]
    figures: bool
    num_threads: Count
    improvement_pairs: tuple[tuple[str, str], ...]
    saturate_rudders: bool  # false: validation tests sailed with the logged rudders
