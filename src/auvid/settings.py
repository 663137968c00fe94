"""Typed settings: the small frozen classes that library code takes instead of the config.

Each setting is declared once, on its settings class: its type and its constraint (``Field``
bounds, ``Literal`` choices); its value, and the comment that says what it means, are in
``conf/``, where a user sets it. The classes are pydantic v2
dataclasses (:func:`settings`), so they keep the dataclass interface the code uses
(``dataclasses.replace``, ``fields``, positional construction) and pydantic validates and converts
every value when one is built, from the config or directly. A stage builds its settings from its
section of the composed configuration::

    settings = from_section(TrainSettings, cfg.train, "train")

``conf/`` is the one home of every value: the classes carry no defaults for keys that ``conf/``
sets; a key in ``conf/`` that no field reads, a missing key, a wrong type or a value out of range
is a one-line ``SettingsError`` naming the dotted key. A rule that ties several fields together
is the class's ``check()`` method, run after the fields are validated.

``SCHEMAS`` names, per top-level key of the config, the settings class that owns it;
``validate(cfg)`` (run by ``auvid.config`` after composing) builds every one of them.
Settings modules import nothing heavy (no torch, mlflow, optuna), so composing stays fast.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import typing
from collections.abc import Mapping
from typing import Annotated, Any, TypeVar

from pydantic import BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError
from pydantic.dataclasses import dataclass as _pydantic_dataclass

T = TypeVar("T")


def _not_bool(value: Any) -> Any:
    if isinstance(value, bool):  # pydantic's lax mode would read true as 1
        raise ValueError("expected a number, not true/false")
    return value


# The numbers of the settings classes: never a boolean, and with their bounds.
Int = Annotated[int, BeforeValidator(_not_bool)]
Float = Annotated[float, BeforeValidator(_not_bool)]
Count = Annotated[Int, Field(ge=1)]  # an integer >= 1 (epochs, sizes, strides, threads)
NonNegativeInt = Annotated[Int, Field(ge=0)]
PositiveFloat = Annotated[Float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[Float, Field(ge=0, allow_inf_nan=False)]

_CONFIG = ConfigDict(extra="forbid", coerce_numbers_to_str=True, arbitrary_types_allowed=True)


def settings(cls: type | None = None, /, *, key: str | None = None):
    """Decorator of a settings class: a frozen pydantic dataclass that rejects unknown keys.

    A value that fails validation when the class is built directly (``Cls(...)``,
    ``dataclasses.replace``) is a one-line ``SettingsError`` naming ``key.field`` (``key``: the
    class's config key, e.g. ``follow.los``; default the class name); ``from_section`` names the
    key it is given instead.
    """
    def wrap(c: type) -> type:
        c = _pydantic_dataclass(c, frozen=True, config=_CONFIG)
        init = c.__init__

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            try:
                init(self, *args, **kwargs)
            except ValidationError as exc:
                raise SettingsError(_one_line(exc, c, key or c.__name__)) from None

        c.__init__ = __init__
        return c

    return wrap if cls is None else wrap(cls)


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
    """Build the settings class ``cls`` from ``section`` (a mapping); ``where`` is its dotted key."""
    data = to_plain(section)
    if not isinstance(data, Mapping):
        raise SettingsError(f"{where}: expected a mapping for {cls.__name__}, got {data!r}")
    try:
        obj = _adapter(cls).validate_python(data)
    except ValidationError as exc:
        raise SettingsError(_one_line(exc, cls, where)) from None
    _check(obj, where)
    return obj


@functools.cache
def _adapter(cls) -> TypeAdapter:
    return TypeAdapter(cls)


def _check(obj: Any, where: str) -> None:
    """Run the cross-field rules (``check()``) of ``obj`` and of every settings object in it,
    innermost first; a ``ValueError`` becomes a ``SettingsError`` that names the key."""
    if isinstance(obj, tuple | list):
        for i, item in enumerate(obj):
            _check(item, f"{where}[{i}]")
        return
    if isinstance(obj, dict):
        for key, item in obj.items():
            _check(item, f"{where}.{key}")
        return
    if not dataclasses.is_dataclass(obj):
        return
    for f in dataclasses.fields(obj):
        _check(getattr(obj, f.name), f"{where}.{f.name}")
    check = getattr(obj, "check", None)
    if callable(check):
        try:
            check()
        except SettingsError:
            raise
        except ValueError as exc:
            raise SettingsError(f"{where}: {exc}") from exc


def _one_line(exc: ValidationError, cls: type, where: str) -> str:
    """pydantic's first error as one line naming the dotted key and the value, e.g.
    ``tune.n_trials=0: Input should be greater than or equal to 1``."""
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = first["loc"]
    if loc and isinstance(loc[0], int):  # a positional argument of a direct construction
        loc = (dataclasses.fields(cls)[loc[0]].name, *loc[1:])
    dict_key = bool(loc) and loc[-1] == "[key]"  # a mapping's key, not its value, is wrong
    if dict_key:
        loc = loc[:-2]
    key = where + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc)
    kind, text = first["type"], first["msg"]
    if dict_key:
        line = f"{key}: key {first['input']!r}: {text}"
    elif kind == "unexpected_keyword_argument":
        known = _known_keys(cls, first["loc"][:-1])
        line = f"{key}: unknown key" + (f" (known: {', '.join(known)})" if known else "")
    elif kind in ("missing", "missing_argument"):
        line = f"{key} is missing"
    elif kind == "value_error":  # a check of the class (no loc) or of one field
        line = (f"{key}={first['input']!r}" if loc else key) + f": {text.removeprefix('Value error, ')}"
    else:
        given = repr(first["input"])
        line = f"{key}={given if len(given) <= 80 else given[:77] + '...'}: {text}"
    return line + (f" (and {len(errors) - 1} more)" if len(errors) > 1 else "")


def _known_keys(cls: type, loc: tuple) -> list[str]:
    """The field names of the settings class found at ``loc`` inside ``cls`` (for an error)."""
    tp: Any = cls
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, type) and dataclasses.is_dataclass(tp) and isinstance(part, str):
            tp = typing.get_type_hints(tp).get(part)
        else:  # an entry of a tuple, list or dict
            args = [a for a in typing.get_args(tp) if a is not Ellipsis]
            tp = args[-1] if args else None
    tp = _unwrap(tp)
    return [f.name for f in dataclasses.fields(tp)] if dataclasses.is_dataclass(tp) else []


def _unwrap(tp: Any) -> Any:
    """``X | None`` -> ``X``; any other type as it is."""
    arms = [a for a in typing.get_args(tp) if a is not type(None)]
    return arms[0] if type(None) in typing.get_args(tp) and len(arms) == 1 else tp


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
