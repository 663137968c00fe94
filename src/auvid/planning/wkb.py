"""A minimal reader for well-known-binary geometries (what pyogrio returns without shapely).

Handles Point, LineString, Polygon and their Multi- forms, 2D or with Z (ISO +1000 or the 0x80000000
flag). Each geometry becomes a list of parts; a part is a list of rings (a point or a line is one
ring), a ring an (n, 2) array of x, y (the z value, if any, is dropped here).
"""

from __future__ import annotations

import struct

import numpy as np


def parse(blob: bytes) -> tuple[str, list[list[np.ndarray]]]:
    """(kind, parts): kind is 'point', 'line' or 'polygon'."""
    kind, parts, _ = _read(memoryview(blob), 0)
    return kind, parts


def _read(buf, pos):
    order = "<" if buf[pos] == 1 else ">"
    (code,) = struct.unpack_from(order + "I", buf, pos + 1)
    pos += 5
    iso = (code & 0x0FFFFFFF) // 1000  # ISO WKB: 1000 = Z, 2000 = M, 3000 = ZM
    has_z = bool(code & 0x80000000) or iso in (1, 3)
    has_m = bool(code & 0x40000000) or iso in (2, 3)
    base = (code & 0x0FFFFFFF) % 1000
    dim = 2 + has_z + has_m
    if base == 1:
        xy = np.frombuffer(buf, dtype=order + "f8", count=dim, offset=pos)[:2]
        return "point", [[xy.reshape(1, 2).copy()]], pos + 8 * dim
    if base == 2:
        ring, pos = _ring(buf, pos, order, dim)
        return "line", [[ring]], pos
    if base == 3:
        (nrings,) = struct.unpack_from(order + "I", buf, pos)
        pos += 4
        rings = []
        for _ in range(nrings):
            ring, pos = _ring(buf, pos, order, dim)
            rings.append(ring)
        return "polygon", [rings], pos
    if base in (4, 5, 6, 7):
        (n,) = struct.unpack_from(order + "I", buf, pos)
        pos += 4
        kind, parts = {4: "point", 5: "line", 6: "polygon", 7: "mixed"}[base], []
        for _ in range(n):
            sub_kind, sub_parts, pos = _read(buf, pos)
            parts.extend(sub_parts)
            kind = sub_kind if base == 7 else kind
        return kind, parts, pos
    raise ValueError(f"unsupported WKB geometry type {code}")


def _ring(buf, pos, order, dim):
    (n,) = struct.unpack_from(order + "I", buf, pos)
    pos += 4
    pts = np.frombuffer(buf, dtype=order + "f8", count=n * dim, offset=pos).reshape(n, dim)
    return pts[:, :2].copy(), pos + 8 * n * dim
