"""Typed settings of the denoising stage: ``conf/denoise/``.

Built by the stage with ``auvid.settings.from_section(DenoiseSettings, cfg.denoise, "denoise")``;
no defaults for keys ``conf/`` sets. Import-light: the wavelet names are checked by
:mod:`auvid.denoise.wavelet` (PyWavelets) only when the settings are built.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated, Literal

from pydantic import Field

from auvid.data.schema import AUTO, auto_channels
from auvid.settings import Count, Float, settings


@settings
class NoiseModelSettings:
    """The Gauss-Markov drift of the noise model (the white part is always from the data)."""

    source: Literal["manifest", "config", "white"]
    colored_std: dict[str, Float]
    colored_tau_s: Float | None


@settings
class FixedChoice:
    basis: str
    level: Count


@settings
class DenoiseSettings:
    channels: tuple[str, ...] | Literal["auto"]  # auto: the linear velocities of the manifest
    bases: tuple[str, ...]
    levels: Annotated[tuple[Count, ...], Field(min_length=1)]
    mode: str
    threshold: Literal["hard", "soft", "improved"]
    alpha: Float
    gamma: Float
    lambda_rule: Literal["universal", "level_mad", "noise_model"]
    noise: NoiseModelSettings
    selection: Literal["sure", "gcv", "fixed"]
    fixed: FixedChoice
    risk: bool
    split: str | None
    compare_thresholds: tuple[Literal["hard", "soft", "improved"], ...]
    paper_test: str | None
    figure_test: str | None
    figure_channel: str
    figures: bool

    def check(self) -> None:
        import pywt  # only PyWavelets' tables (the denoiser itself pulls in scipy)

        if self.channels != AUTO:
            check_channels(self.channels)
        for basis in (*self.bases, self.fixed.basis):
            if basis not in pywt.wavelist(kind="discrete"):
                raise ValueError(f"unknown wavelet basis {basis!r}: use a discrete PyWavelets "
                                 "wavelet (pywt.wavelist(kind='discrete'))")
        if self.mode not in pywt.Modes.modes:
            raise ValueError(f"unknown boundary mode {self.mode!r}: choose one of "
                             f"{list(pywt.Modes.modes)}")


    def for_dataset(self, dofs, where: str) -> DenoiseSettings:
        """These settings with ``channels: auto`` resolved to the linear velocities among the
        dataset's ``dofs`` (its manifest, ``where``); explicit channels are kept."""
        if self.channels != AUTO:
            return self
        channels = auto_channels(dofs)
        if not channels:
            raise ValueError(f"denoise.channels=auto: {where} lists no linear velocity (u, v, w) "
                             f"among its DOFs {list(dofs)}; name the channels in denoise.channels")
        return replace(self, channels=tuple(channels))


NEVER_FILTERED = ("t", "delta1", "delta2")


def check_channels(channels, available=None) -> list[str]:
    channels = [str(c) for c in channels]
    if not channels:
        raise ValueError("denoise.channels is empty: name at least one column (e.g. [u, v, w])")
    refused = [c for c in channels if c in NEVER_FILTERED]
    if refused:
        raise ValueError(f"denoise.channels {refused}: time and rudder angles are never filtered "
                         f"(rudders are the commanded inputs); remove them from denoise.channels")
    if len(set(channels)) != len(channels):
        raise ValueError(f"denoise.channels has duplicates: {channels}")
    if available is not None:
        missing = [c for c in channels if c not in available]
        if missing:
            raise ValueError(f"denoise.channels {missing} are not columns of the data "
                             f"(have {sorted(available)})")
    return channels

