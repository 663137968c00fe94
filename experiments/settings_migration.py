"""What did declaring the settings once (pydantic) change: code, errors, values?

    python experiments/settings_migration.py lines
    python experiments/settings_migration.py errors
    python experiments/settings_migration.py dump > settings.json

Issue 32, point 4 asks for the lines of settings code and the errors for a wrong key, a wrong type
and an out-of-range value, before and after the settings are declared once, and for a study whose
results do not change. Run each command in a checkout of the commit before and of the commit
after and compare (the figures are recorded in ``benchmarks/README.md``):

* ``lines``: code lines (no blank, comment or docstring lines) of every settings class that
  ``auvid.settings.SCHEMAS`` reaches, of ``auvid/settings.py`` (the converter) and the number of
  ``check()`` / ``__post_init__`` methods those classes still carry;
* ``errors``: the one-line error ``auvid`` prints for a set of bad overrides of ``params.yaml``;
* ``dump``: every section of ``params.yaml`` built into its settings, as JSON of field values and
  their Python types; two commits whose dumps are equal hand every stage the same settings.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import io
import json
import sys
import textwrap
import tokenize
import typing
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

# (what is wrong, override of params.yaml)
BAD = [
    ("wrong key", "tune.n_trails=40"),
    ("wrong key (nested)", "follow.los.kapa=0.1"),
    ("wrong type", "tune.n_trials=forty"),
    ("wrong type (bool)", "follow.los.reset_integral_on_switch=maybe"),
    ("out of range", "tune.n_trials=0"),
    ("out of range (float)", "train.early_stopping_fraction=0.95"),
    ("out of range (nested)", "follow.los.kappa=-1"),
    ("wrong choice", "tune.objective.kind=two_step"),
    ("wrong choice (list)", "evaluate.modes=[one-step,free-wheeling]"),
    ("cross-field", "tune.only_dof=x"),
]


def settings_classes() -> list[type]:
    from auvid.settings import SCHEMAS, schema_class

    seen: dict[type, None] = {}

    def walk(cls):
        if cls in seen:
            return
        seen[cls] = None
        for tp in typing.get_type_hints(cls).values():
            stack = [tp]
            while stack:
                t = stack.pop()
                if isinstance(t, type) and dataclasses.is_dataclass(t):
                    walk(t)
                stack.extend(typing.get_args(t))

    for path in SCHEMAS.values():
        if path:
            walk(schema_class(path))
    return list(seen)


def code_lines(source: str) -> int:
    """Lines holding code: no blank, comment-only or docstring lines."""
    source = textwrap.dedent(source)
    doc_lines: set[int] = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(getattr(body[0], "value", None), ast.Constant) \
                and isinstance(body[0].value.value, str):
            doc_lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                        tokenize.DEDENT, tokenize.ENDMARKER):
            continue
        lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - doc_lines)


def lines() -> None:
    import auvid.settings

    classes = settings_classes()
    decl = sum(code_lines(inspect.getsource(c)) for c in classes)
    fields = sum(len(dataclasses.fields(c)) for c in classes)
    checks = sum(1 for c in classes for m in ("check", "__post_init__") if m in c.__dict__)
    check_lines = sum(code_lines(inspect.getsource(c.__dict__[m])) for c in classes
                      for m in ("check", "__post_init__") if m in c.__dict__)
    conv = code_lines(Path(auvid.settings.__file__).read_text())
    print("| what | lines |\n| --- | --- |")
    print(f"| settings classes ({len(classes)} classes, {fields} fields) | {decl} |")
    print(f"| of which check() / __post_init__ methods ({checks}) | {check_lines} |")
    print(f"| auvid/settings.py (the converter and the schema table) | {conv} |")
    print(f"| total | {decl + conv} |")


def errors() -> None:
    from auvid.config import ConfigError, load_params

    print("| what | override | error |\n| --- | --- | --- |")
    for what, override in BAD:
        try:
            load_params(ROOT / "params.yaml", [override])
            message = "(accepted)"
        except ConfigError as exc:
            message = str(exc)
        print(f"| {what} | `{override}` | `{message}` |")


def plain(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__type__": type(value).__qualname__,
                **{f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return {"__type__": type(value).__name__, "items": [plain(v) for v in value]}
    return {"__type__": type(value).__name__, "value": value}


def dump() -> None:
    from omegaconf import OmegaConf

    from auvid.settings import SCHEMAS, from_section, schema_class

    cfg = OmegaConf.load(ROOT / "params.yaml")
    out = {key: plain(from_section(schema_class(path), cfg[key], key))
           for key, path in SCHEMAS.items() if path and key in cfg}
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    print()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["lines", "errors", "dump"])
    {"lines": lines, "errors": errors, "dump": dump}[parser.parse_args().what]()
