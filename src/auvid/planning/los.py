"""Exact, conservative 3D line of sight between voxel centres.

A voxel ``(i, j, k)`` is the closed cube ``[i-1/2, i+1/2] x [j-1/2, j+1/2] x [k-1/2, k+1/2]``. The
segment between two voxel centres has line of sight when every voxel it touches is free, where
"touches" includes passing exactly through an edge or a corner: then all voxels sharing that edge
(4) or corner (8) count. This is the supercover of the segment, walked like Amanatides & Woo's
voxel traversal (1987, "A fast voxel traversal algorithm for ray tracing") but with the crossing
times in exact integer arithmetic so that ties (edge and corner crossings) are detected exactly.

With this rule the line of sight of a single diagonal move is exactly the Moving AI "no corner
cutting" rule: every voxel of the move's bounding box must be free.
"""

from __future__ import annotations

import numpy as np

from auvid._jit import njit


@njit(cache=True)
def line_of_sight(blocked, ny, nz, ai, aj, ak, bi, bj, bk):
    """True when the segment between the centres of voxels a and b touches no blocked voxel.

    ``blocked`` is the flattened (C order) occupancy grid of shape ``(nx, ny, nz)``; a and b must
    lie inside it (then so does every voxel the segment touches).
    """
    di, dj, dk = bi - ai, bj - aj, bk - ak
    si = 1 if di > 0 else (-1 if di < 0 else 0)
    sj = 1 if dj > 0 else (-1 if dj < 0 else 0)
    sk = 1 if dk > 0 else (-1 if dk < 0 else 0)
    adi, adj, adk = abs(di), abs(dj), abs(dk)
    # Parametrise p(t) = a + t (b - a), t in [0, 1]; scale t by T = 2 P (P = product of the
    # non-zero |d|) so that every boundary crossing t = (2m + 1) / (2 |d|) is an integer.
    p = 1
    if adi:
        p *= adi
    if adj:
        p *= adj
    if adk:
        p *= adk
    t_end = 2 * p
    never = t_end + 1
    ti = p // adi if adi else never
    tj = p // adj if adj else never
    tk = p // adk if adk else never
    step_i = 2 * p // adi if adi else 0
    step_j = 2 * p // adj if adj else 0
    step_k = 2 * p // adk if adk else 0
    i, j, k = ai, aj, ak
    if blocked[(i * ny + j) * nz + k]:
        return False
    while True:
        t = min(ti, min(tj, tk))
        if t >= t_end:
            return True
        ci = 1 if ti == t else 0
        cj = 1 if tj == t else 0
        ck = 1 if tk == t else 0
        # Every voxel sharing the crossed face / edge / corner: step any non-empty subset of
        # the axes crossed at this instant.
        for mi in range(ci + 1):
            for mj in range(cj + 1):
                for mk in range(ck + 1):
                    if mi + mj + mk == 0:
                        continue
                    if blocked[((i + mi * si) * ny + j + mj * sj) * nz + k + mk * sk]:
                        return False
        if ci:
            i += si
            ti += step_i
        if cj:
            j += sj
            tj += step_j
        if ck:
            k += sk
            tk += step_k


def supercover(a, b) -> np.ndarray:
    """All voxels the segment between the centres of a and b touches (edges and corners included).

    A reference implementation for tests and figures: brute force over the bounding box, each voxel
    tested exactly (segment against closed cube, in rational arithmetic via the slab method).
    """
    from fractions import Fraction

    a = [int(v) for v in a]
    b = [int(v) for v in b]
    lo = [min(x, y) for x, y in zip(a, b, strict=True)]
    hi = [max(x, y) for x, y in zip(a, b, strict=True)]
    out = []
    for i in range(lo[0], hi[0] + 1):
        for j in range(lo[1], hi[1] + 1):
            for k in range(lo[2], hi[2] + 1):
                t0, t1 = Fraction(0), Fraction(1)
                for c, s, e in zip((i, j, k), a, b, strict=True):
                    d = e - s
                    lo_c, hi_c = Fraction(2 * c - 1, 2), Fraction(2 * c + 1, 2)
                    if d == 0:
                        if not lo_c <= s <= hi_c:
                            t0, t1 = Fraction(1), Fraction(0)
                        continue
                    u, v = (lo_c - s) / d, (hi_c - s) / d
                    t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
                if t0 <= t1:
                    out.append((i, j, k))
    return np.array(out, dtype=np.int64).reshape(-1, 3)
