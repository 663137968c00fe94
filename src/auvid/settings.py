"""Typed settings: the small frozen dataclasses that library code takes instead of the config.

A stage builds them from its section of the composed configuration::

    settings = from_section(TrainSettings, cfg.train, "train")

``conf/`` is the one home of every value: the dataclasses carry no defaults for keys that ``conf/``
sets, a key in ``conf/`` that no field reads is an error naming it, and so is a field that
``conf/`` does not set. Values are converted to the field's annotated type (``int``, ``float``,
``str``, ``bool``, ``X | None``, ``tuple[X, ...]``, ``dict[str, X]``, ``Literal[...]`` and nested
dataclasses), so a wrong type is an error at compose time, not deep inside a stage.

``SCHEMAS`` names, per top-level key of the config, the settings class that owns it;
``validate(cfg)`` (run by ``auvid.config`` after composing) builds every one of them.
Settings modules import nothing heavy (no torch, mlflow, optuna), so composing stays fast.
"""

from __future__ import annotations

import dataclasses
import importlib
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

T = TypeVar("T")

# top-level config key -> "module:Class" of the settings that own that section. A key listed with
# None is plain data read as a whole (study_name, seed).
SCHEMAS: dict[str, str | None] = {
    "study_name": None,
    "seed": None,
    "report": "auvid.reporting.settings:ReportSettings",
    "vehicle": "auvid.vehicle.vessel:Vessel",
    "importer": "auvid.data.importer:ImportSettings",
    "model": "auvid.models.settings:ModelSettings",
    "train": "auvid.models.settings:TrainSettings",
    "tune": "auvid.tuning.settings:TuneSettings",
    "evaluate": "auvid.evaluation.settings:EvaluateSettings",
    "study": "auvid.config:StudySettings",
    "paths": "auvid.config:PathSettings",
    "tracking": "auvid.tracking:TrackingSettings",
    "progress": "auvid.progress:ProgressSettings",
    "maneuvers": "auvid.vehicle.settings:ManeuversSettings",
    "simulate": "auvid.vehicle.settings:SimulateSettings",
    "denoise": "auvid.denoise.settings:DenoiseSettings",
    "follow": "auvid.control.settings:FollowSettings",
    "plan": "auvid.planning.settings:PlanSettings",
    "benchmark": "auvid.tuning.comparison:BenchmarkSettings",
}


class SettingsError(ValueError):
    """A config section does not match its settings class; the message names the key."""


def to_plain(section: Any) -> Any:
    """An OmegaConf node (or anything already plain) as plain dicts, lists and scalars."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf
    except ImportError:  # pragma: no cover - omegaconf is a dependency
        return section
    if isinstance(section, DictConfig | ListConfig):
        return OmegaConf.to_container(section, resolve=True)
    return section


def from_section(cls: type[T], section: Any, where: str) -> T:
    """Build the dataclass ``cls`` from ``section`` (a mapping); ``where`` is its dotted key."""
    data = to_plain(section)
    if not isinstance(data, Mapping):
        raise SettingsError(f"{where}: expected a mapping for {cls.__name__}, got {data!r}")
    return _build(cls, data, where)


def _build(cls, data: Mapping, where: str):
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise SettingsError(f"{where}: unknown key(s) {', '.join(f'{where}.{k}' for k in unknown)} "
                            f"(known: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        key = f"{where}.{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise SettingsError(f"{key} is missing")
            continue
        kwargs[name] = _convert(hints[name], data[name], key)
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise SettingsError(f"{where}: {exc}") from exc
    check = getattr(obj, "check", None)
    if callable(check):
        try:
            check()
        except SettingsError:
            raise
        except ValueError as exc:
            raise SettingsError(f"{where}: {exc}") from exc
    return obj


def _convert(tp, value, key: str):
    origin, args = get_origin(tp), get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arm in args:
            if arm is type(None):
                continue
            try:
                return _convert(arm, value, key)
            except SettingsError as exc:
                errors.append(str(exc))
        raise SettingsError(errors[0] if len(errors) == 1 else f"{key}: {value!r} matches none of {tp}")
    if value is None:
        raise SettingsError(f"{key} must not be null (expected {getattr(tp, '__name__', tp)})")
    if origin is Literal:
        if value not in args:
            raise SettingsError(f"{key}={value!r}: choose one of {list(args)}")
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise SettingsError(f"{key}: expected a mapping, got {value!r}")
        return _build(tp, value, key)
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise SettingsError(f"{key}: expected a list, got {value!r}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise SettingsError(f"{key}: expected {len(args)} entries, got {list(value)}")
            items = [_convert(a, v, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True))]
        else:
            arm = args[0] if args else Any
            items = [_convert(arm, v, f"{key}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin in (dict, Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise SettingsError(f"{key}: expected a mapping, got {value!r}")
        vt = args[1] if len(args) == 2 else Any
        return {str(k): _convert(vt, v, f"{key}.{k}") for k, v in value.items()}
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise SettingsError(f"{key}={value!r} must be true or false")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
            raise SettingsError(f"{key}={value!r} must be an integer")
        return int(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise SettingsError(f"{key}={value!r} must be a number")
        try:
            return float(value)
        except ValueError as exc:
            raise SettingsError(f"{key}={value!r} must be a number") from exc
    if tp is str:
        if isinstance(value, Mapping | list | tuple):
            raise SettingsError(f"{key}={value!r} must be a string")
        return str(value)
    return value


def schema_class(path: str):
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


def validate(cfg) -> None:
    """Build the settings of every section ``SCHEMAS`` names; a top-level key it does not know,
    or a section that does not match its class, is a ``SettingsError`` naming the key."""
    data = to_plain(cfg)
    unknown = sorted(k for k in data if k not in SCHEMAS)
    if unknown:
        raise SettingsError(f"unknown top-level config key(s) {unknown} (known: {list(SCHEMAS)})")
    for key, path in SCHEMAS.items():
        if path is None or key not in data:
            continue
        from_section(schema_class(path), data[key], key)
