"""A from-scratch A* on the same graph as :class:`DStarLite`, for benchmark ratios.

Written the fast CPython way too (flat ids on a padded grid, heapq, octile heuristic), so the
ratio ``A* time / D* Lite replan time`` compares two good implementations, not a straw man.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from uwbnav.planning.grid import Cell

SQRT2 = math.sqrt(2.0)
_K = SQRT2 - 1.0


class AStar:
    """Plans from scratch on every call; ``expanded`` counts the last call's expansions."""

    def __init__(self, blocked: np.ndarray) -> None:
        rows, cols = blocked.shape
        self._rows, self._cols = rows, cols
        self._w = cols + 2
        padded = np.ones((rows + 2, cols + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = np.asarray(blocked, dtype=bool)
        self._blocked = bytearray(padded.tobytes())
        self.expanded = 0

    def plan(self, start: Cell, goal: Cell) -> list[Cell]:
        """Shortest path (1 / √2 step costs, no corner cutting); ``[]`` if unreachable."""
        w = self._w
        blocked = self._blocked
        s = (start[0] + 1) * w + start[1] + 1
        t = (goal[0] + 1) * w + goal[1] + 1
        self.expanded = 0
        if blocked[s] or blocked[t]:
            return []
        tr, tc = divmod(t, w)
        g: dict[int, float] = {s: 0.0}
        parent: dict[int, int] = {s: -1}
        closed: set[int] = set()
        heap = [(0.0, 0.0, s)]
        steps = (
            (1, 1.0, 0, 0),
            (-1, 1.0, 0, 0),
            (w, 1.0, 0, 0),
            (-w, 1.0, 0, 0),
            *tuple((dr + dc, SQRT2, dr, dc) for dr in (w, -w) for dc in (1, -1)),
        )
        k = _K
        expanded = 0
        while heap:
            _, _gu_neg, u = heapq.heappop(heap)
            if u in closed:
                continue
            closed.add(u)
            expanded += 1
            if u == t:
                break
            gu = g[u]
            for off, length, a, b in steps:
                v = u + off
                if blocked[v] or (a and (blocked[u + a] or blocked[u + b])) or v in closed:
                    continue
                nv = gu + length
                if nv < g.get(v, math.inf):
                    g[v] = nv
                    parent[v] = u
                    r, c = divmod(v, w)
                    dr = r - tr if r > tr else tr - r
                    dc = c - tc if c > tc else tc - c
                    heapq.heappush(heap, (nv + (dc + k * dr if dr < dc else dr + k * dc), -nv, v))
        self.expanded = expanded
        if t not in parent:
            return []
        out = []
        u = t
        while u != -1:
            r, c = divmod(u, w)
            out.append((r - 1, c - 1))
            u = parent[u]
        return out[::-1]
