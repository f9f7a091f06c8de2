"""From a cell path to a few waypoints: line-of-sight simplification on the walker's grid.

A shortcut from waypoint ``i`` to a later path cell ``j`` is taken only if every cell the straight
segment touches is free for the walker (the inflated grid, so the body radius still holds), it
enters the safety band only on cells the path itself crosses (a chord is never tangent to the
lethal inflation where the path kept its distance), and it runs no closer to walls than the path
it replaces (its worst wall-cost multiplier is not above the replaced cells'). Fewer waypoints
mean fewer prompts and a more natural walking line.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from uwbnav.planning.grid import Cell


def segment_cells(a: Cell, b: Cell) -> tuple[list[Cell], list[Cell]]:
    """Cells the segment between the centres of ``a`` and ``b`` crosses, and corner cells.

    The second list holds the side cells where the segment passes exactly through a cell
    corner: they must be free too (the walker never squeezes between two diagonal obstacles),
    but the segment does not run through them.
    """
    r, c = a
    dr, dc = b[0] - r, b[1] - c
    nr, nc = abs(dr), abs(dc)
    sr, sc = (1 if dr > 0 else -1), (1 if dc > 0 else -1)
    out = [(r, c)]
    corners: list[Cell] = []
    ir = ic = 0
    while ir < nr or ic < nc:
        # Which cell border does the segment cross next? Compare (0.5 + ic)/nc with (0.5 + ir)/nr.
        d = (1 + 2 * ic) * nr - (1 + 2 * ir) * nc
        if d == 0:
            corners.append((r, c + sc))
            corners.append((r + sr, c))
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif d < 0:
            c += sc
            ic += 1
        else:
            r += sr
            ir += 1
        out.append((r, c))
    return out, corners


def _shortcut_ok(
    blocked: np.ndarray,
    cost: np.ndarray | None,
    path: Sequence[Cell],
    i: int,
    j: int,
    band: np.ndarray | None = None,
) -> bool:
    cells, corners = segment_cells(path[i], path[j])
    rows, cols = blocked.shape
    for r, c in corners:
        if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
            return False
    worst_path = 1.0 if cost is None else max(float(cost[p]) for p in path[i : j + 1])
    own: set[Cell] | None = None
    for r, c in cells:
        if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
            return False
        if cost is not None and cost[r, c] > worst_path + 1e-9:
            return False
        if band is not None and band[r, c]:
            if own is None:
                own = set(path[i : j + 1])
            if (r, c) not in own:
                return False
    return True


def simplify(
    path: Sequence[Cell],
    blocked: np.ndarray,
    cost: np.ndarray | None = None,
    *,
    min_spacing_cells: float = 0.0,
    band: np.ndarray | None = None,
) -> list[int]:
    """Indices into ``path`` of the waypoints (first and last always included).

    ``band`` (bool, like ``blocked``) marks the safety band: a shortcut may cross a band cell
    only if the path itself does.

    A waypoint closer than ``min_spacing_cells`` to the previous one is dropped when the
    shortcut past it is itself clear, so two prompts never come a step apart.

    From each waypoint the next is the farthest path cell found in sight by a galloping then
    binary search (line of sight along a path is nearly monotone, so this finds the farthest in
    O(log n) checks instead of n).
    """
    n = len(path)
    if n <= 2:
        return list(range(n))
    out = [0]
    i = 0
    while i < n - 1:
        good = i + 1
        step = 1
        bad = None
        while True:
            j = min(i + 2 * step, n - 1)
            if j <= good:
                break
            if _shortcut_ok(blocked, cost, path, i, j, band):
                good = j
                if j == n - 1:
                    break
                step *= 2
            else:
                bad = j
                break
        if bad is not None:
            lo, hi = good, bad
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if _shortcut_ok(blocked, cost, path, i, mid, band):
                    lo = mid
                else:
                    hi = mid
            good = lo
        out.append(good)
        i = good
    if min_spacing_cells <= 0 or len(out) <= 2:
        return out
    kept = [out[0]]
    for k in range(1, len(out) - 1):
        a, b, nxt = path[kept[-1]], path[out[k]], out[k + 1]
        if math.dist(a, b) < min_spacing_cells and _shortcut_ok(blocked, cost, path, kept[-1], nxt, band):
            continue
        kept.append(out[k])
    kept.append(out[-1])
    return kept


def polyline_length(points: Sequence[tuple[float, float]]) -> float:
    """Total length of a polyline in metres."""
    return sum(math.dist(a, b) for a, b in itertools.pairwise(points))
