"""D* Lite, the optimized version of Koenig & Likhachev (2002, fig. 4), on an 8-connected grid.

The search runs backwards from the goal: ``g(s)`` and ``rhs(s)`` estimate the cost from ``s`` to
the goal, ``rhs(s) = min over successors s' of c(s, s') + g(s')`` (the paper's §2.3), a cell is
consistent when ``g = rhs``, and the open list is ordered by the key
``[min(g, rhs) + h(s_start, s) + km; min(g, rhs)]``. When the walker moves, ``km`` grows by the
heuristic distance moved instead of re-keying the queue; when cells change, only the tails of
edges whose cost changed have their ``rhs`` repaired, and the search fixes what that reaches.

Graph: a step to one of the 8 neighbours; a diagonal step only when both cells it passes
between are free (no corner cutting). A step from ``a`` to ``b`` costs its geometric length
(1 or √2 cells) times the mean of the two cells' cost multipliers. Without multipliers (the
CONTRACTS.md planner API) every multiplier is 1, so a step costs 1 or √2. Multipliers are ≥ 1,
which keeps the octile distance an admissible, consistent heuristic, and the mean makes every
edge symmetric, so predecessors and successors are the same cells with the same costs.

Exact arithmetic. Sums of 1 and √2 in floating point make keys that should be equal differ in
the last bits; a tolerance in the comparisons does not fix that, because the heap still orders
entries by those bits (an entry one ulp above the top but with a smaller ``k2`` is never looked
at, and the search stops early with a wrong path). So costs are integers: a straight step is
``2**20`` units, a diagonal ``round(√2 * 2**20)`` (relative error 3e-7), times the sum of the two
cells' multipliers in 1/64 steps. Every sum is an integer held exactly in a float (paths stay
below 2**53), so ties are exact, the heap order is the key order, and ``g == rhs`` is exact.

How it stays fast in CPython: cells are integer ids into a grid padded with a ring of permanent
obstacles (no bounds checks), state lives in flat preallocated lists, neighbour offsets are
precomputed ints, the open list is a heapq with lazy deletion (an entry is stale when its cell
has become consistent), and nothing numpy reaches the hot loop.

Large maps are seeded: one backward Dijkstra over the whole grid by scipy gives ``g = rhs`` =
the true cost-to-goal for every cell, which is a valid, fully consistent D* Lite state, so the
first ``plan()`` only reads the path and every later repair is the usual local search.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Mapping

import numpy as np

from uwbnav.errors import MapError
from uwbnav.planning.grid import Cell, OccupancyGrid

INF = math.inf
#: Cost units of one straight step per unit of weight, and of one diagonal step.
STRAIGHT = float(1 << 20)
DIAGONAL = float(round(math.sqrt(2.0) * (1 << 20)))
#: Cell weights are multipliers in steps of 1/64: weight 64 = multiplier 1.
WEIGHT_STEP = 64
_UNIT_W = float(WEIGHT_STEP)
#: Cost of a straight step between two cells of multiplier 1: the unit "one cell".
CELL = STRAIGHT * 2 * WEIGHT_STEP
_HS = CELL  # octile heuristic: HS per straight cell of the longer axis ...
_HK = (DIAGONAL - STRAIGHT) * 2 * WEIGHT_STEP  # ... plus HK per cell of the shorter one

#: Grids with more free cells than this are seeded by a scipy Dijkstra on the first plan. The
#: compiled full search (~0.3 µs a cell) beats the pure-Python goal-directed one from a few
#: thousand cells on, and a fully consistent start state makes every later drift free.
SEED_MIN_CELLS = 2_000


class DStarLite:
    """Incremental shortest paths from a moving start to a fixed goal on an :class:`OccupancyGrid`.

    >>> grid = OccupancyGrid.from_array(np.zeros((5, 5)))
    >>> p = DStarLite(grid, start=(0, 0), goal=(4, 4))
    >>> len(p.plan())
    5

    ``cost`` (optional, shape of the grid, values ≥ 1, used in steps of 1/64) multiplies step
    costs as described in the module docstring. ``seed``: ``True``/``False`` forces or forbids
    the scipy seeding of the first plan, ``None`` seeds when the grid has more than
    ``SEED_MIN_CELLS`` free cells. The grid is copied: later changes go through ``update_cells``.
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        start: Cell,
        goal: Cell,
        *,
        cost: np.ndarray | None = None,
        seed: bool | None = None,
    ) -> None:
        rows, cols = grid.shape
        self._rows = rows
        self._cols = cols
        w = cols + 2
        self._w = w
        n = (rows + 2) * w
        padded = np.ones((rows + 2, cols + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = grid.blocked
        self._blocked = bytearray(padded.tobytes())
        # Per-cell weights q (multiplier * 64); a step a→b costs length * (q[a] + q[b]).
        if cost is None:
            self._q: list[float] = [_UNIT_W] * n
            self._uniform = True
        else:
            self._q = _weights(cost, rows, cols)
            self._uniform = False
        self._n = n
        self._start = self._id(start, "start")
        self._goal = self._id(goal, "goal")
        self._last = self._start
        self._km = 0.0
        self._g: list[float] = [INF] * n
        self._rhs: list[float] = [INF] * n
        self._heap: list[tuple[float, float, int]] = []
        self._initialised = False
        self._seed = seed
        self._straight = (1, -1, w, -w)
        # (offset, corner a, corner b): a diagonal needs both corner cells free.
        self._diag = ((w + 1, 1, w), (w - 1, -1, w), (-w + 1, 1, -w), (-w - 1, -1, -w))
        self._steps = tuple((off, STRAIGHT, 0, 0) for off in self._straight) + tuple(
            (off, DIAGONAL, a, b) for off, a, b in self._diag
        )
        self.stats: dict[str, int | bool] = {
            "expanded": 0,  # cumulative D* Lite expansions
            "last_expanded": 0,  # expansions of the last plan()
            "seeded": False,
            "seeded_cells": 0,  # cells the scipy seed settled (reachable cells), 0 if not seeded
            "last_seeded": 0,  # seeded cells of the last plan() (non-zero only on the seeding one)
        }

    # -- public API (CONTRACTS.md) -----------------------------------------------------------

    @property
    def start(self) -> Cell:
        """The current start cell ``(r, c)``."""
        return self._cell(self._start)

    @property
    def goal(self) -> Cell:
        """The goal cell ``(r, c)``."""
        return self._cell(self._goal)

    def is_blocked(self, cell: Cell) -> bool:
        """The planner's current view of a cell (after ``update_cells``)."""
        return bool(self._blocked[self._id(cell, "cell")])

    def plan(self) -> list[Cell]:
        """Shortest path from the start to the goal as ``(r, c)`` cells, both ends included.

        ``[]`` when the goal cannot be reached, including when the start or goal is blocked.
        """
        before = int(self.stats["expanded"])
        self.stats["last_seeded"] = 0
        if not self._initialised:
            self._initialise()
        if self._start != self._last:
            self._km += self._h(self._last, self._start)
            self._last = self._start
        self._compute_shortest_path()
        self.stats["last_expanded"] = int(self.stats["expanded"]) - before
        return self._extract_path()

    def update_cells(self, changes: Mapping[Cell, bool]) -> int:
        """Apply obstacle changes (``True`` = now blocked); returns how many cells really changed."""
        q = self._q
        out: dict[int, tuple[int, float]] = {}
        for cell, now_blocked in changes.items():
            i = self._id(cell, "cell")
            out[i] = (1 if now_blocked else 0, q[i])
        return self._apply(out)

    def update_costs(self, changes: Mapping[Cell, tuple[bool, float]]) -> int:
        """Apply ``{(r, c): (blocked, cost multiplier ≥ 1)}``; returns how many cells really changed."""
        out: dict[int, tuple[int, float]] = {}
        for cell, (now_blocked, mult) in changes.items():
            m = float(mult)
            if not (m >= 1.0 and math.isfinite(m)):
                raise ValueError(f"cost multiplier of cell {cell} must be a finite number ≥ 1, got {mult!r}")
            out[self._id(cell, "cell")] = (1 if now_blocked else 0, float(round(m * WEIGHT_STEP)))
        return self._apply(out)

    def move_start(self, cell: Cell) -> None:
        """The walker is now at ``cell``; call ``plan()`` for the path from there."""
        self._start = self._id(cell, "start")

    def cost_to_goal(self, cell: Cell | None = None) -> float:
        """Cost in cells of the best path from ``cell`` (default: the start); ``inf`` if none.

        Exact for the start after ``plan()``; for other cells it is the current estimate.
        """
        i = self._start if cell is None else self._id(cell, "cell")
        g, r = self._g[i], self._rhs[i]
        return (r if r < g else g) / CELL

    def path_cost(self, path: list[Cell]) -> float:
        """Cost in cells of a cell path under this planner's step costs (``inf`` if a step is illegal)."""
        ids = [self._id(c, "cell") for c in path]
        return sum(self._step_cost(a, b) for a, b in itertools.pairwise(ids)) / CELL

    # -- internals -----------------------------------------------------------------------------

    def _id(self, cell: Cell, what: str) -> int:
        r, c = int(cell[0]), int(cell[1])
        if not (0 <= r < self._rows and 0 <= c < self._cols):
            raise MapError(f"{what} cell {(r, c)} is outside the {self._rows} x {self._cols} grid")
        return (r + 1) * self._w + (c + 1)

    def _cell(self, i: int) -> Cell:
        r, c = divmod(i, self._w)
        return (r - 1, c - 1)

    def _h(self, a: int, b: int) -> float:
        ar, ac = divmod(a, self._w)
        br, bc = divmod(b, self._w)
        dr = abs(ar - br)
        dc = abs(ac - bc)
        return dc * _HS + dr * _HK if dr < dc else dr * _HS + dc * _HK

    def _step_cost(self, a: int, b: int) -> float:
        blocked = self._blocked
        if blocked[a] or blocked[b]:
            return INF
        d = b - a
        w = self._w
        if d in (1, -1, w, -w):
            return STRAIGHT * (self._q[a] + self._q[b])
        if d in (w + 1, w - 1, -w + 1, -w - 1):
            dr = w if d > 0 else -w
            if blocked[a + dr] or blocked[a + d - dr]:
                return INF
            return DIAGONAL * (self._q[a] + self._q[b])
        return INF

    def _initialise(self) -> None:
        self._initialised = True
        seed = self._seed
        if seed is None:
            seed = (len(self._blocked) - sum(self._blocked)) > SEED_MIN_CELLS
        if seed:
            self._seed_with_dijkstra()
            return
        goal = self._goal
        self._rhs[goal] = 0.0
        # Queued even when blocked: it must settle (g = 0) if it is freed later.
        self._heap.append((self._h(self._start, goal), 0.0, goal))

    def _seed_with_dijkstra(self) -> None:
        from scipy.sparse.csgraph import dijkstra

        goal = self._goal
        self.stats["seeded"] = True
        self._heap = []
        self._km = 0.0
        self._last = self._start
        if self._blocked[goal]:
            self._g = [INF] * self._n
            self._rhs = [INF] * self._n
            self._g[goal] = self._rhs[goal] = 0.0
            return
        graph = self._csr_graph()
        dist = dijkstra(graph, directed=False, indices=goal)
        del graph
        settled = int(np.isfinite(dist).sum())
        self.stats["seeded_cells"] = self.stats["last_seeded"] = settled
        g = dist.tolist()
        del dist
        g[goal] = 0.0
        self._g = g
        self._rhs = list(g)

    def _csr_graph(self) -> object:
        """The grid graph as a CSR matrix, one entry per undirected edge (built without COO)."""
        from scipy.sparse import csr_matrix

        n = self._n
        w = self._w
        free = np.frombuffer(self._blocked, dtype=np.uint8) == 0
        m = n - w - 1  # sources whose forward neighbours all lie inside the array

        def at(k: int) -> np.ndarray:  # free[u + k] for u in [0, m)
            if k >= 0:
                return free[k : k + m]
            return np.concatenate((np.zeros(-k, dtype=bool), free[: m + k]))

        base = free[:m]
        # Forward neighbours in increasing offset order, so every CSR row comes out sorted.
        offs = (1, w - 1, w, w + 1)
        lengths = (STRAIGHT, DIAGONAL, STRAIGHT, DIAGONAL)
        mask = np.zeros((n, 4), dtype=bool)
        mask[:m, 0] = base & at(1)
        mask[:m, 1] = base & at(w - 1) & at(-1) & at(w)
        mask[:m, 2] = base & at(w)
        mask[:m, 3] = base & at(w + 1) & at(1) & at(w)
        indptr = np.zeros(n + 1, dtype=np.int32)
        np.cumsum(mask.sum(axis=1, dtype=np.int32), out=indptr[1:])
        nb = np.arange(n, dtype=np.int32)[:, None] + np.array(offs, dtype=np.int32)
        indices = nb[mask]
        del nb
        if self._uniform:
            data = np.broadcast_to(np.array(lengths) * (2 * _UNIT_W), (n, 4))[mask]
        else:
            q = np.asarray(self._q, dtype=np.float64)
            cost = np.zeros((n, 4))
            for k, (off, length) in enumerate(zip(offs, lengths, strict=True)):
                cost[:m, k] = length * (q[:m] + q[off : off + m])
            data = cost[mask]
            del cost, q
        return csr_matrix((data, indices, indptr), shape=(n, n))

    def _apply(self, changes: dict[int, tuple[int, float]]) -> int:
        """Change cells one at a time, repairing rhs the way the optimized D* Lite does.

        For every edge whose cost changed: a cheaper edge can only lower ``rhs`` of its tail
        (one comparison); a dearer or removed one forces a recomputation only if ``rhs`` of the
        tail came through it. Recomputations run once, after the whole batch.
        """
        blocked = self._blocked
        q = self._q
        todo = [(i, b, qi) for i, (b, qi) in changes.items() if blocked[i] != b or q[i] != qi]
        if not todo:
            return 0
        self._uniform = self._uniform and all(qi == _UNIT_W for _, _, qi in todo)
        if not self._initialised:
            for i, b, qi in todo:
                blocked[i] = b
                q[i] = qi
            return len(todo)
        if self._start != self._last:
            self._km += self._h(self._last, self._start)
            self._last = self._start
        g = self._g
        rhs = self._rhs
        goal = self._goal
        recompute: set[int] = set()
        touched: set[int] = set()
        for i, b, qi in todo:
            edges = self._edges_around(i)
            old = [
                INF
                if blocked[s] or blocked[t] or (ca and (blocked[ca] or blocked[cb]))
                else length * (q[s] + q[t])
                for s, t, length, ca, cb in edges
            ]
            blocked[i] = b
            q[i] = qi
            for (s, t, length, ca, cb), c_old in zip(edges, old, strict=True):
                if blocked[s] or blocked[t] or (ca and (blocked[ca] or blocked[cb])):
                    c_new = INF
                else:
                    c_new = length * (q[s] + q[t])
                if c_new == c_old:
                    continue
                for a, z in ((s, t), (t, s)):
                    if a == goal:
                        continue
                    if c_new < c_old:
                        cand = c_new + g[z]
                        if cand < rhs[a]:
                            rhs[a] = cand
                            touched.add(a)
                    elif rhs[a] == c_old + g[z]:
                        recompute.add(a)
        for a in recompute:
            rhs[a] = self._min_succ(a)
        for a in touched | recompute:
            self._update_vertex(a)
        return len(todo)

    def _edges_around(self, i: int) -> list[tuple[int, int, float, int, int]]:
        """Edges whose cost depends on cell ``i``: its own 8 and the 4 diagonals past its corners.

        Each as ``(a, b, length, corner, corner)``; straight edges have corners 0 (none).
        """
        w = self._w
        n, e, s, west = i + w, i + 1, i - w, i - 1
        st, dg = STRAIGHT, DIAGONAL
        return [
            (i, n, st, 0, 0), (i, e, st, 0, 0), (i, s, st, 0, 0), (i, west, st, 0, 0),
            (i, n + 1, dg, n, e), (i, n - 1, dg, n, west), (i, s + 1, dg, s, e), (i, s - 1, dg, s, west),
            (n, e, dg, i, n + 1), (e, s, dg, i, s + 1), (s, west, dg, i, s - 1), (west, n, dg, i, n - 1),
        ]  # fmt: skip

    def _min_succ(self, s: int) -> float:
        """``min over successors s' of c(s, s') + g(s')``, unrolled (it is the costliest inner call)."""
        blocked = self._blocked
        if blocked[s]:
            return INF
        g = self._g
        q = self._q
        w = self._w
        qs = q[s]
        n = s + w
        so = s - w
        e = s + 1
        wst = s - 1
        bn = blocked[n]
        be = blocked[e]
        bs = blocked[so]
        bw = blocked[wst]
        best = INF
        if not bn:
            best = g[n] + STRAIGHT * (qs + q[n])
        if not be:
            v = g[e] + STRAIGHT * (qs + q[e])
            if v < best:
                best = v
        if not bs:
            v = g[so] + STRAIGHT * (qs + q[so])
            if v < best:
                best = v
        if not bw:
            v = g[wst] + STRAIGHT * (qs + q[wst])
            if v < best:
                best = v
        if not (bn or be):
            t = n + 1
            if not blocked[t]:
                v = g[t] + DIAGONAL * (qs + q[t])
                if v < best:
                    best = v
        if not (bn or bw):
            t = n - 1
            if not blocked[t]:
                v = g[t] + DIAGONAL * (qs + q[t])
                if v < best:
                    best = v
        if not (bs or be):
            t = so + 1
            if not blocked[t]:
                v = g[t] + DIAGONAL * (qs + q[t])
                if v < best:
                    best = v
        if not (bs or bw):
            t = so - 1
            if not blocked[t]:
                v = g[t] + DIAGONAL * (qs + q[t])
                if v < best:
                    best = v
        return best

    def _update_vertex(self, s: int) -> None:
        gs = self._g[s]
        rs = self._rhs[s]
        if gs != rs:  # consistent cells leave their stale queue entries to be skipped
            m = rs if rs < gs else gs
            heapq.heappush(self._heap, (m + self._h(self._start, s) + self._km, m, s))

    def _compute_shortest_path(self) -> None:
        # Everything the loop touches is a local: attribute lookups cost as much as the work.
        g = self._g
        rhs = self._rhs
        heap = self._heap
        blocked = self._blocked
        q = self._q
        uniform = self._uniform
        heappush = heapq.heappush
        heappop = heapq.heappop
        min_succ = self._min_succ
        start = self._start
        goal = self._goal
        km = self._km
        w = self._w
        sr, sc = divmod(start, w)
        straight = self._straight
        diag = self._diag
        hs = _HS
        hk = _HK
        c_s = STRAIGHT * 2 * _UNIT_W
        c_d = DIAGONAL * 2 * _UNIT_W
        expanded = 0
        while heap:
            top = heap[0]
            gs = g[start]
            rs = rhs[start]
            ms = rs if rs < gs else gs
            if gs == rs and top >= (ms + km, ms):
                break
            k1, k2, u = heappop(heap)
            gu = g[u]
            ru = rhs[u]
            if gu == ru:
                continue  # stale entry: the cell became consistent after it was queued
            m = ru if ru < gu else gu
            ur, uc = divmod(u, w)
            dr = ur - sr if ur > sr else sr - ur
            dc = uc - sc if uc > sc else sc - uc
            kn1 = m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km
            if k1 < kn1 or (k1 == kn1 and k2 < m):
                heappush(heap, (kn1, m, u))
                continue
            expanded += 1
            if gu > ru:
                # Over-consistent: settle g and offer it to every predecessor.
                g[u] = ru
                if blocked[u]:
                    continue
                if uniform:
                    cs = ru + c_s
                    cd = ru + c_d
                    for off in straight:
                        s = u + off
                        if blocked[s] or cs >= rhs[s]:
                            continue
                        rhs[s] = cs
                        gs = g[s]
                        if gs == cs:
                            continue
                        m = cs if cs < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
                    for off, a, b in diag:
                        s = u + off
                        if blocked[s] or cd >= rhs[s] or blocked[u + a] or blocked[u + b]:
                            continue
                        rhs[s] = cd
                        gs = g[s]
                        if gs == cd:
                            continue
                        m = cd if cd < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
                else:
                    qu = q[u]
                    for off in straight:
                        s = u + off
                        if blocked[s]:
                            continue
                        cand = ru + STRAIGHT * (qu + q[s])
                        if cand >= rhs[s]:
                            continue
                        rhs[s] = cand
                        gs = g[s]
                        if gs == cand:
                            continue
                        m = cand if cand < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
                    for off, a, b in diag:
                        s = u + off
                        if blocked[s] or blocked[u + a] or blocked[u + b]:
                            continue
                        cand = ru + DIAGONAL * (qu + q[s])
                        if cand >= rhs[s]:
                            continue
                        rhs[s] = cand
                        gs = g[s]
                        if gs == cand:
                            continue
                        m = cand if cand < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
            else:
                # Under-consistent: forget g; predecessors whose rhs came through u recompute it.
                g[u] = INF
                if not blocked[u]:
                    qu = q[u]
                    for off in straight:
                        s = u + off
                        if blocked[s] or s == goal or rhs[s] != gu + STRAIGHT * (qu + q[s]):
                            continue
                        rhs[s] = rs = min_succ(s)
                        gs = g[s]
                        if gs == rs:
                            continue
                        m = rs if rs < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
                    for off, a, b in diag:
                        s = u + off
                        if (
                            blocked[s]
                            or s == goal
                            or blocked[u + a]
                            or blocked[u + b]
                            or rhs[s] != gu + DIAGONAL * (qu + q[s])
                        ):
                            continue
                        rhs[s] = rs = min_succ(s)
                        gs = g[s]
                        if gs == rs:
                            continue
                        m = rs if rs < gs else gs
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
                if ru < INF:
                    # u itself is now inconsistent the other way round (g = inf > rhs).
                    dr = ur - sr if ur > sr else sr - ur
                    dc = uc - sc if uc > sc else sc - uc
                    heappush(heap, (ru + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, ru, u))
        self.stats["expanded"] = int(self.stats["expanded"]) + expanded

    def _extract_path(self) -> list[Cell]:
        start = self._start
        goal = self._goal
        blocked = self._blocked
        if blocked[start] or blocked[goal]:
            return []
        if start == goal:
            return [self._cell(start)]
        if not self._rhs[start] < INF:
            return []
        g = self._g
        q = self._q
        w = self._w
        steps = self._steps
        path = [start]
        u = start
        prev = steps[0]
        # g falls by at least one step's cost per step, so a longer walk means a broken state.
        for _ in range(self._n):
            if u == goal:
                out = []
                for i in path:
                    r, c = divmod(i, w)
                    out.append((r - 1, c - 1))
                return out
            qu = q[u]
            # The previous direction goes first so that ties keep walking straight.
            best = INF
            best_step = prev
            for step in (prev, *steps):
                off, length, a, b = step
                s = u + off
                if blocked[s] or (a and (blocked[u + a] or blocked[u + b])):
                    continue
                v = g[s] + length * (qu + q[s])
                if v < best:
                    best = v
                    best_step = step
            if not best < INF:
                return []
            u += best_step[0]
            path.append(u)
            prev = best_step
        return []


def _weights(cost: np.ndarray, rows: int, cols: int) -> list[float]:
    arr = np.asarray(cost, dtype=np.float64)
    if arr.shape != (rows, cols):
        raise ValueError(f"cost array has shape {arr.shape}, the grid is {(rows, cols)}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 1.0):
        raise ValueError("cost multipliers must be finite and ≥ 1")
    padded = np.full((rows + 2, cols + 2), float(WEIGHT_STEP))
    padded[1:-1, 1:-1] = np.round(arr * WEIGHT_STEP)
    # Share one float object per distinct value: maps have few distinct multipliers.
    values, inverse = np.unique(padded.ravel(), return_inverse=True)
    vals = values.tolist()
    return [vals[i] for i in inverse.tolist()]
