"""The exact conservative line of sight against a brute-force supercover (rational arithmetic)."""

import numpy as np
import pytest

from auvid.planning.los import line_of_sight, supercover


def _los(grid, a, b):
    return bool(line_of_sight(np.ascontiguousarray(grid, np.uint8).ravel(), grid.shape[1],
                              grid.shape[2], *a, *b))


def test_supercover_counts_all_voxels_at_edges_and_corners():
    # through a corner: all 8 voxels of the bounding box
    assert len(supercover((0, 0, 0), (1, 1, 1))) == 8
    # through an edge (face diagonal): the 4 voxels of the square
    assert len(supercover((0, 0, 0), (1, 1, 0))) == 4
    # (0,0,0)->(2,2,0) passes the edges at (0.5, 0.5) and (1.5, 1.5)
    cells = {tuple(c) for c in supercover((0, 0, 0), (2, 2, 0))}
    assert cells == {(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (1, 2, 0), (2, 2, 0)}


@pytest.mark.parametrize("blocked_cell", [(1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1)])
def test_diagonal_move_needs_its_whole_bounding_box(blocked_cell):
    grid = np.zeros((2, 2, 2), bool)
    grid[blocked_cell] = True
    assert not _los(grid, (0, 0, 0), (1, 1, 1))
    in_face = blocked_cell[2] == 0
    assert _los(grid, (0, 0, 0), (1, 1, 0)) is (not in_face)


def test_line_of_sight_equals_supercover_on_random_segments():
    rng = np.random.default_rng(1)
    disagreements = 0
    for _ in range(400):
        shape = tuple(rng.integers(2, 9, 3))
        grid = rng.random(shape) < 0.08
        a = tuple(int(rng.integers(0, s)) for s in shape)
        # favour degenerate directions (ties) half of the time
        if rng.random() < 0.5:
            step = rng.integers(-2, 3, 3)
            n = int(rng.integers(1, 4))
            b = tuple(int(np.clip(a[m] + n * step[m], 0, shape[m] - 1)) for m in range(3))
        else:
            b = tuple(int(rng.integers(0, s)) for s in shape)
        grid[a] = grid[b] = False
        expected = not any(grid[tuple(c)] for c in supercover(a, b))
        disagreements += _los(grid, a, b) != expected
    assert disagreements == 0
