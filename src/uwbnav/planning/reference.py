"""An independent, deliberately plain Dijkstra on the same graph as :class:`DStarLite`.

It shares no code with the incremental planner (tuples instead of ids, its own edge rule), so
the property tests can hold D* Lite to it: same 8-connected grid, no corner cutting, a step
costs its length (1 or √2) times the mean of the two cells' cost multipliers.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from uwbnav.planning.grid import Cell

_MOVES = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


def step_allowed(blocked: np.ndarray, a: Cell, b: Cell) -> bool:
    """True if one step from ``a`` to neighbour ``b`` is legal (both free, no corner cut)."""
    rows, cols = blocked.shape
    (ar, ac), (br, bc) = a, b
    if max(abs(ar - br), abs(ac - bc)) != 1:
        return False
    for r, c in ((ar, ac), (br, bc), (ar, bc), (br, ac)):
        if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
            return False
    return True


def step_cost(cost: np.ndarray | None, a: Cell, b: Cell) -> float:
    """Cost of a legal step: geometric length times the mean multiplier of its two cells."""
    length = math.sqrt(2.0) if a[0] != b[0] and a[1] != b[1] else 1.0
    if cost is None:
        return length
    return length * (float(cost[a]) + float(cost[b])) / 2.0


def cost_to_goal(blocked: np.ndarray, goal: Cell, cost: np.ndarray | None = None) -> dict[Cell, float]:
    """Exact cost from every reachable cell to ``goal`` (cells not in the dict are unreachable)."""
    blocked = np.asarray(blocked, dtype=bool)
    if blocked[goal]:
        return {}
    dist: dict[Cell, float] = {goal: 0.0}
    heap: list[tuple[float, Cell]] = [(0.0, goal)]
    done: set[Cell] = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for dr, dc in _MOVES:
            v = (u[0] + dr, u[1] + dc)
            if not step_allowed(blocked, v, u):
                continue
            nd = d + step_cost(cost, v, u)
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return dist


def path_cost(blocked: np.ndarray, path: list[Cell], cost: np.ndarray | None = None) -> float:
    """Cost of a cell path, ``inf`` if any step is illegal (obstacle, corner cut, jump)."""
    total = 0.0
    for a, b in itertools.pairwise(path):
        if not step_allowed(blocked, a, b):
            return math.inf
        total += step_cost(cost, a, b)
    return total
