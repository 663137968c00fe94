"""Which way of declaring settings once removes more code and keeps one-line errors?

    python experiments/settings_choice.py

Issue 32, point 4: the settings are modelled by frozen dataclasses, a hand-written converter
(``auvid.settings``) and ``check()`` methods. Two ways to declare each setting once are compared
on one real section, ``tune`` (``auvid.tuning.settings``: 4 classes, 23 fields, nested classes, a
``dict`` of ranges, ``Literal`` choices, range and cross-field rules):

* ``today``: the dataclasses of ``auvid.tuning.settings`` through ``auvid.settings.from_section``;
* ``pydantic``: pydantic v2 models (``extra="forbid"``, ``Field`` constraints, ``Literal``), the
  cross-field rules in one ``model_validator``, and a 12-line function that turns a
  ``ValidationError`` into one line naming the dotted key;
* ``structured``: Hydra structured configs (the same dataclasses, merged by
  ``OmegaConf.structured``), which check keys and types but have no range constraints, no
  ``Literal`` (``Enum`` instead) and no unions, so the range and cross-field rules stay
  ``check()`` methods.

For each it prints the lines of declaration (code lines, no blank, comment or docstring lines)
and the error for a wrong key, a wrong type, an out-of-range value, a wrong choice and a
cross-field rule, with the conf/ defaults and one override each. The declarations below are
written for this measurement only; nothing in auvid imports them.
"""

from __future__ import annotations

import ast
import copy
import inspect
import textwrap
from dataclasses import dataclass, field
from enum import Enum
from typing import Literal

# ---- pydantic v2 -------------------------------------------------------------------------------
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

SAMPLERS = ("dbo", "dbo-centroid", "tpe", "cmaes", "random", "gp", "qmc")
Sampler = Literal["dbo", "dbo-centroid", "tpe", "cmaes", "random", "gp", "qmc"]
HPARAMS = ("lr", "weight_decay", "neurons", "keys")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class PSpaceEntry(Strict):
    low: float
    high: float
    log: bool
    int: bool

    @model_validator(mode="after")
    def _ordered(self):
        if not self.low < self.high:
            raise ValueError(f"low={self.low} must be below high={self.high}")
        return self


class PObjective(Strict):
    kind: Literal["one_step", "multi_step", "free_run"]
    horizon: int = Field(ge=1)
    stride: int = Field(ge=1)
    holdout: tuple[str, ...]

    @model_validator(mode="after")
    def _holdout(self):
        if self.holdout and self.kind != "free_run":
            raise ValueError(f"holdout {list(self.holdout)} needs kind free_run")
        return self


class PRung(Strict):
    epochs: int | None = Field(ge=1)
    window_stride: int | None = Field(ge=1)


class PTune(Strict):
    dofs: tuple[str, ...]
    samplers: tuple[Sampler, ...]
    sampler: Sampler
    only_dof: str | None
    only_sampler: str | None
    n_trials: int = Field(ge=1)
    population: int = Field(ge=1)
    batch: int = Field(ge=1)
    epochs: int | None = Field(ge=1)
    window_stride: int = Field(ge=1)
    stack: int = Field(ge=1)
    rungs: tuple[PRung, ...]
    reduction: int = Field(ge=2)
    objective: PObjective
    storage: str | None
    heartbeat_s: float
    space: dict[str, PSpaceEntry]

    @model_validator(mode="after")
    def _rules(self):
        for key, allowed in (("only_dof", self.dofs), ("only_sampler", self.samplers)):
            value = getattr(self, key)
            if value is not None and value not in allowed:
                raise ValueError(f"{key}={value!r} is not in {list(allowed)}")
        if sorted(self.space) != sorted(HPARAMS):
            raise ValueError(f"space must name exactly {list(HPARAMS)}")
        return self


def pydantic_section(cls, data, where: str):
    """``cls(**data)``, a ``ValidationError`` as one line naming the dotted key (an unknown key
    first: a misspelt key is also a missing one)."""
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        e = errors[0]
        loc = ".".join(str(p) for p in (where, *e["loc"]))
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"].removeprefix(
            "Value error, ")
        got = f" (got {e['input']!r})" if e["type"] not in ("missing", "extra_forbidden") and \
            not isinstance(e["input"], dict) else ""
        more = f"; and {len(errors) - 1} more" if len(errors) > 1 else ""
        raise ValueError(f"{loc}: {msg}{got}{more}") from None


# ---- Hydra structured configs ------------------------------------------------------------------
KindEnum = Enum("KindEnum", {k: k for k in ("one_step", "multi_step", "free_run")})


@dataclass
class SSpaceEntry:
    low: float
    high: float
    log: bool
    int: bool


@dataclass
class SObjective:
    kind: KindEnum
    horizon: int
    stride: int
    holdout: list[str]


@dataclass
class SRung:
    epochs: int | None
    window_stride: int | None


@dataclass
class STune:
    dofs: list[str]
    samplers: list[str]  # no Literal: checked below
    sampler: str
    only_dof: str | None
    only_sampler: str | None
    n_trials: int
    population: int
    batch: int
    epochs: int | None
    window_stride: int
    stack: int
    rungs: list[SRung]
    reduction: int
    objective: SObjective
    storage: str | None
    heartbeat_s: float
    space: dict[str, SSpaceEntry] = field(default_factory=dict)

    def check(self) -> None:
        for s in (*self.samplers, self.sampler):
            if s not in SAMPLERS:
                raise ValueError(f"tune.samplers / tune.sampler: unknown sampler {s!r}")
        for k in ("n_trials", "population", "batch", "stack", "window_stride"):
            if getattr(self, k) < 1:
                raise ValueError(f"tune.{k}={getattr(self, k)} must be >= 1")
        if self.epochs is not None and self.epochs < 1:
            raise ValueError("tune.epochs must be >= 1")
        if self.reduction < 2:
            raise ValueError(f"tune.reduction={self.reduction} must be >= 2")
        if self.objective.horizon < 1 or self.objective.stride < 1:
            raise ValueError("tune.objective.horizon and stride must be >= 1")
        if self.objective.holdout and self.objective.kind.name != "free_run":
            raise ValueError("tune.objective.holdout needs kind free_run")
        for key, allowed in (("only_dof", self.dofs), ("only_sampler", self.samplers)):
            value = getattr(self, key)
            if value is not None and value not in allowed:
                raise ValueError(f"tune.{key}={value!r} is not in {list(allowed)}")
        if sorted(self.space) != sorted(HPARAMS):
            raise ValueError(f"tune.space must name exactly {list(HPARAMS)}")
        for name, e in self.space.items():
            if not e.low < e.high:
                raise ValueError(f"tune.space.{name}: low={e.low} must be below high={e.high}")
        for r in self.rungs:
            for k in ("epochs", "window_stride"):
                if getattr(r, k) is not None and getattr(r, k) < 1:
                    raise ValueError(f"tune.rungs: {k} must be >= 1")


def structured_section(cls, data, where: str):
    """The section merged onto ``cls``'s schema, then its ``check()``; OmegaConf's errors are one
    line with ``full_key``."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        merged = OmegaConf.merge(OmegaConf.structured(cls), data)
        obj = OmegaConf.to_object(merged)
    except OmegaConfBaseException as exc:
        raise ValueError(f"{where}.{exc.full_key}: {str(exc).splitlines()[0]}") from None
    obj.check()
    return obj


# ---- the measurement ---------------------------------------------------------------------------
def code_lines(*objects) -> int:
    """Lines of code of the objects' source: no blank, comment or docstring lines."""
    total = 0
    for obj in objects:
        src = textwrap.dedent(inspect.getsource(obj))
        doc_lines = set()
        for node in ast.walk(ast.parse(src)):
            body = getattr(node, "body", None)
            if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                    getattr(body[0], "value", None), ast.Constant) and isinstance(
                    body[0].value.value, str):
                doc_lines |= set(range(body[0].lineno, body[0].end_lineno + 1))
        total += sum(1 for i, line in enumerate(src.splitlines(), 1)
                     if line.strip() and not line.strip().startswith("#") and i not in doc_lines)
    return total


def _set(data: dict, key: str, value) -> dict:
    *path, leaf = key.split(".")
    for p in path:
        data = data[p]
    data[leaf] = value


def _rename(data: dict, old: str, new: str) -> None:
    data[new] = data.pop(old)


CASES = {  # (what, the change to the composed defaults)
    "wrong key": ("tune.n_trails=40", lambda d: _rename(d, "n_trials", "n_trails")),
    "wrong type": ("tune.n_trials=forty", lambda d: _set(d, "n_trials", "forty")),
    "out of range": ("tune.n_trials=0", lambda d: _set(d, "n_trials", 0)),
    "wrong choice": ("tune.objective.kind=two_step",
                     lambda d: _set(d, "objective.kind", "two_step")),
    "cross-field": ("tune.only_dof=x", lambda d: _set(d, "only_dof", "x")),
}


def main() -> None:
    import auvid.settings as converter
    import auvid.tuning.settings as today
    from auvid.config import compose
    from auvid.settings import from_section, to_plain

    def today_section(data):
        return from_section(today.TuneSettings, data, "tune")

    variants = {
        "today": (today_section,
                  code_lines(today.SpaceEntry, today.ObjectiveSettings, today.RungSettings,
                             today.TuneSettings),
                  code_lines(converter.from_section, converter._build, converter._convert)),
        "pydantic": (lambda d: pydantic_section(PTune, d, "tune"),
                     code_lines(Strict, PSpaceEntry, PObjective, PRung, PTune),
                     code_lines(pydantic_section)),
        "structured": (lambda d: structured_section(STune, d, "tune"),
                       code_lines(SSpaceEntry, SObjective, SRung, STune) + 1,  # + KindEnum
                       code_lines(structured_section)),
    }
    base = to_plain(compose([]).tune)
    print("| | today | pydantic | structured |\n| --- | --- | --- | --- |")
    print("| declaration lines (tune section) | "
          + " | ".join(str(v[1]) for v in variants.values()) + " |")
    print("| converter lines (shared by every section) | "
          + " | ".join(str(v[2]) for v in variants.values()) + " |")
    for build, _, _ in variants.values():
        build(copy.deepcopy(base))  # the defaults pass everywhere
    for case, (override, change) in CASES.items():
        cells = []
        for build, _, _ in variants.values():
            data = copy.deepcopy(base)
            change(data)
            try:
                build(data)
                cells.append("(accepted)")
            except Exception as exc:  # noqa: BLE001 - the message is what is measured
                lines = str(exc).splitlines()
                cells.append(f"`{lines[0]}`" + (f" (+{len(lines) - 1} lines)" if len(lines) > 1
                                                else ""))
        print(f"| {case} (`{override}`) | " + " | ".join(cells) + " |")

if __name__ == "__main__":
    main()
