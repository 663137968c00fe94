"""What a running stage says while it runs: counted progress with rate and time left.

In a terminal a :class:`Progress` is a tqdm bar on standard error. Without one (CI, ``dvc repro``
piped to a file) it writes a plain line when another ``every_pct`` percent is done or
``interval_s`` seconds have passed since its last line, whichever comes first, so a log gets a
bounded number of lines and never a carriage return. ``verbosity``:

* ``quiet``: no progress, no per-model lines; errors, warnings and each stage's summary line only;
* ``normal``: progress and the stage's findings;
* ``verbose``: also a line per model or study as it finishes.

The verbosity is ``progress.verbosity`` (conf/config.yaml), overridden by ``$AUVID_VERBOSITY`` and
by ``auvid <stage> --quiet`` / ``--verbose``. Nothing here changes a result, so no stage of
``dvc.yaml`` depends on these settings.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from typing import Annotated, Literal, TextIO

from pydantic import Field

from auvid.settings import Float, settings

Verbosity = Literal["quiet", "normal", "verbose"]
LEVELS: dict[str, int] = {"quiet": 0, "normal": 1, "verbose": 2}
ENV = "AUVID_VERBOSITY"


@settings
class ProgressSettings:
    """``progress`` (conf/config.yaml, where each key is explained): how much a stage says while
    it runs."""

    verbosity: Verbosity = "normal"
    interval_s: Annotated[Float, Field(gt=0)] = 30.0
    every_pct: Annotated[Float, Field(gt=0, le=100)] = 5.0
    terminal: Literal["auto", "always", "never"] = "auto"


_current = ProgressSettings()
_started = time.perf_counter()  # when this process's stage began (reset by ``configure``)


def configure(settings: ProgressSettings | None = None, verbosity: str | None = None) -> ProgressSettings:
    """Set the process's progress settings: ``settings`` (the config's), then ``$AUVID_VERBOSITY``,
    then ``verbosity`` (the command line's ``--quiet`` / ``--verbose``), the last one given wins."""
    global _current, _started
    _started = time.perf_counter()
    s = settings or ProgressSettings()
    for source, value in ((ENV, os.environ.get(ENV) or None), ("--quiet/--verbose", verbosity)):
        if value is None:
            continue
        if value not in LEVELS:
            raise ValueError(f"{source}: verbosity {value!r} is not one of {list(LEVELS)}")
        s = dataclasses.replace(s, verbosity=value)
    _current = s
    return s


def configure_from(cfg, verbosity: str | None = None) -> ProgressSettings:
    """``configure`` with the ``progress`` section of a composed config (defaults without one)."""
    section = cfg.get("progress") if cfg is not None else None
    if section is None:
        return configure(None, verbosity)
    from auvid.settings import from_section

    return configure(from_section(ProgressSettings, section, "progress"), verbosity)


def level() -> int:
    return LEVELS[_current.verbosity]


def say(text: str, min_level: Literal["normal", "verbose"] = "normal") -> None:
    """Print a line of a stage's output unless the verbosity is below ``min_level``."""
    if level() >= LEVELS[min_level]:
        print(text, flush=True)


def summary(stage: str, text: str, start: float | None = None) -> None:
    """A stage's closing line, printed at every verbosity: what it wrote and how long it took
    (since ``start``, a ``time.perf_counter()``; by default since ``configure``)."""
    took = format_duration(time.perf_counter() - (_started if start is None else start))
    print(f"[{stage}] done in {took}: {text}", flush=True)


def format_duration(seconds: float) -> str:
    """``75`` -> ``1m15s``; ``3725`` -> ``1h02m``; unknown -> ``?``."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    s = int(round(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


def _is_terminal(stream: TextIO) -> bool:
    mode = _current.terminal
    if mode != "auto":
        return mode == "always"
    try:
        return stream.isatty() and os.environ.get("TERM", "") != "dumb"
    except (AttributeError, ValueError):
        return False


class Progress:
    """``total`` units of work of a stage (``desc``, counted in ``unit``), with rate and time left.

    ``update(n)`` adds done units, ``set(done)`` sets them (fractions allowed: a model half-way
    through its epochs); ``note`` is shown after the counts (for example the best score so far).
    Use it as a context manager, or call ``close``. The time left is the work left at the rate so
    far.

    Args:
        stage: the stage's name, the prefix of every line (``[train]``).
        desc: what is counted, e.g. ``"DTCN ensembles"``.
        total: units planned (> 0).
        unit: the unit's name in the rate, e.g. ``"model"``.
        stream: where it writes (standard error by default).
    """

    def __init__(self, stage: str, desc: str, total: float, unit: str = "it",
                 stream: TextIO | None = None):
        self.stage, self.desc, self.unit = stage, desc, unit
        self.total = float(total)
        self.done, self.note = 0.0, ""
        self.stream = stream if stream is not None else sys.stderr
        self.start = self._last_t = time.perf_counter()
        self._last_pct = 0.0
        self._bar = None
        self._closed = False
        s = _current
        self.enabled = level() >= LEVELS["normal"] and self.total > 0
        if self.enabled and _is_terminal(self.stream):
            from tqdm.auto import tqdm

            self._bar = tqdm(total=self.total, desc=f"[{stage}] {desc}", unit=unit,
                             file=self.stream, dynamic_ncols=True, mininterval=0.5, leave=True,
                             bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} [{elapsed}<{remaining},"
                                        " {rate_fmt}]{postfix}")
        self._every = s.every_pct
        self._interval = s.interval_s

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- counting ---------------------------------------------------------------------------------
    def update(self, n: float = 1.0, note: str | None = None) -> None:
        self.set(self.done + n, note)

    def set(self, done: float, note: str | None = None) -> None:
        if not self.enabled or self._closed:
            return
        done = min(max(float(done), 0.0), self.total)
        self.done = done
        if note is not None:
            self.note = note
        if self._bar is not None:
            self._bar.n = done
            if note is not None:
                self._bar.set_postfix_str(note, refresh=False)
            if done >= self.total:
                self._bar.refresh()  # the last count is always shown
            else:
                self._bar.update(0)  # redrawn at most every mininterval
            return
        now = time.perf_counter()
        pct = 100.0 * done / self.total
        if pct >= self._last_pct + self._every or now - self._last_t >= self._interval:
            self._line(now)

    def extend(self, total: float) -> None:
        """Plan more work than at the start (``total`` units in all, never fewer than done)."""
        if not self.enabled or self._closed:
            return
        self.total = max(float(total), self.done)
        if self._bar is not None:
            self._bar.total = self.total
            self._bar.refresh()
        self._last_pct = self._pct_step()

    def close(self) -> None:
        if not self.enabled or self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif self.done > 0 and self._last_pct < 100.0 * self.done / self.total:
            self._line(time.perf_counter())

    # -- plain lines ------------------------------------------------------------------------------
    def eta_s(self, now: float | None = None) -> float:
        """Seconds left at the rate so far (inf before any work is done)."""
        elapsed = (now or time.perf_counter()) - self.start
        if self.done <= 0:
            return math.inf
        return elapsed * (self.total - self.done) / self.done

    def text(self, now: float | None = None) -> str:
        now = now or time.perf_counter()
        elapsed = now - self.start
        pct = 100.0 * self.done / self.total
        rate = self.done / elapsed if elapsed >= 1.0 else 0.0  # no rate from a blink
        rate_txt = (f"{rate:.3g} {self.unit}/s" if rate >= 1 else
                    f"{rate * 60:.3g} {self.unit}/min" if rate > 0 else f"- {self.unit}/s")
        note = f" | {self.note}" if self.note else ""
        return (f"[{self.stage}] {self.desc}: {self.done:.4g}/{self.total:.4g} ({pct:.0f}%), "
                f"{rate_txt}, elapsed {format_duration(elapsed)}, "
                f"left ~{format_duration(self.eta_s(now))}{note}")

    def _line(self, now: float) -> None:
        print(self.text(now), file=self.stream, flush=True)
        self._last_t = now
        self._last_pct = self._pct_step()

    def _pct_step(self) -> float:
        """The percent done, down to a whole ``every_pct`` step (where the next line is due from)."""
        return math.floor(100.0 * self.done / self.total / self._every) * self._every


__all__ = ["LEVELS", "Progress", "ProgressSettings", "configure", "configure_from", "format_duration", "level",
           "say", "summary"]
