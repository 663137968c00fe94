"""Typed settings of the evaluate stage (``conf/evaluate/``). Import-light."""

from __future__ import annotations

from dataclasses import dataclass

from auvid.models.settings import SettingsValueError

REFERENCES = ("denoised", "truth")
MODES = ("one-step", "free-running")


@dataclass(frozen=True)
class EvaluateSettings:
    methods: tuple[str, ...]
    references: tuple[str, ...]
    modes: tuple[str, ...]
    figures: bool
    num_threads: int
    improvement_pairs: tuple[tuple[str, str], ...]
    saturate_rudders: bool  # false: validation tests sailed with the logged rudders

    def check(self) -> None:
        bad = [r for r in self.references if r not in REFERENCES]
        if bad or not self.references:
            raise SettingsValueError(f"evaluate.references={list(self.references)}: each must be "
                                     f"one of {list(REFERENCES)}")
        bad = [m for m in self.modes if m not in MODES]
        if bad or not self.modes:
            raise SettingsValueError(f"evaluate.modes={list(self.modes)}: each must be one of "
                                     f"{list(MODES)}")
        if self.num_threads < 1:
            raise SettingsValueError("evaluate.num_threads must be >= 1")
