"""numba's ``njit`` when numba is installed, else a no-op decorator (same code, pure Python, slower).

The planners and the free-running engine's recurrence are written once as plain loops over numpy
arrays; numba compiles them to machine code (``cache=True``: compiled once per machine, then loaded
from ``__pycache__``).
"""

from __future__ import annotations

try:
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda fn: fn

__all__ = ["HAVE_NUMBA", "njit"]
