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
planner API of docs/architecture.md) every multiplier is 1, so a step costs 1 or √2. Multipliers are ≥ 1,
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
obstacles (no bounds checks), state lives in flat preallocated containers, neighbour offsets are
precomputed ints, the open list is a heapq with lazy deletion (an entry is stale when its cell
has become consistent), and nothing numpy reaches the hot loop. Small grids keep their state in
lists (the fastest to index); big ones in ``array('d')``/``bytearray``: a third of the memory, and
nothing for the cyclic garbage collector to walk (a full collection walked the lists of a
1000 x 1000 floor in 33 ms, and landed in the middle of replans).

Lazy ``rhs`` on the way up. When a cell's ``g`` rises (an under-consistent expansion), every
predecessor whose ``rhs`` came through it needs ``rhs`` recomputed over its 8 successors; behind a
new obstacle a cell is hit once per optimal successor (a grid has many ties), most of them before
it is ever looked at. Such a predecessor is only marked *dirty*: its stored ``rhs`` is a lower
bound of the true one (successors' ``g`` only rose since, or a lower value was offered and taken
exactly), so the key it is queued with is a lower bound too, and ``rhs`` is recomputed once, when
the cell is popped. The start is never left dirty (the stop test reads its ``rhs``).

Large maps are seeded: one backward Dijkstra over the whole grid by scipy gives ``g = rhs`` =
the true cost-to-goal for every cell, which is a valid, fully consistent D* Lite state, so the
first ``plan()`` only reads the path and every later repair is the usual local search.
"""

from __future__ import annotations

import heapq
import itertools
import math
from array import array
from collections.abc import Mapping, MutableSequence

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
#: Padded grids up to this many cells keep their state in lists (indexing a list is 2-3x faster
#: than an ``array``); bigger ones use ``array('d')`` and ``bytearray`` (8 instead of 32 bytes a
#: cell for ``g``, and invisible to the garbage collector). 2**17 = a 360 x 360 grid.
LIST_MAX_CELLS = 1 << 17

Floats = MutableSequence[float]
Flags = MutableSequence[int]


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
        self._n = n
        self._small = n <= LIST_MAX_CELLS
        padded = np.ones((rows + 2, cols + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = grid.blocked
        self._blocked: Flags = padded.ravel().tolist() if self._small else bytearray(padded.tobytes())
        del padded
        # Per-cell weights q (multiplier * 64); a step a→b costs length * (q[a] + q[b]). Without a
        # cost map they are made on first use, after the seeding (its memory peak) is over.
        self._q: Floats | None = None
        self._uniform = cost is None
        if cost is not None:
            self._q = self._weights(cost)
        self._start = self._id(start, "start")
        self._goal = self._id(goal, "goal")
        self._last = self._start
        self._km = 0.0
        # g, rhs and the dirty flags exist from the first plan() on (see _initialise).
        self._g: Floats = []
        self._rhs: Floats = []
        self._dirty: Flags = []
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

    # -- public API (docs/architecture.md) -------------------------------------------------------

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
        self._catch_up_start()
        if self._dirty[self._start]:
            self._refresh(self._start)
        self._compute_shortest_path()
        self.stats["last_expanded"] = int(self.stats["expanded"]) - before
        return self._extract_path()

    def update_cells(self, changes: Mapping[Cell, bool]) -> int:
        """Apply obstacle changes (``True`` = now blocked); returns how many cells really changed."""
        q = self._ensure_q()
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
        if not self._initialised:
            return INF
        g = self._g[i]
        r = self._min_succ(i) if self._dirty[i] else self._rhs[i]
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

    def _floats(self, value: float) -> Floats:
        """A new per-cell float container filled with ``value`` (list or ``array('d')``)."""
        if self._small:
            return [value] * self._n
        return array("d", [value]) * self._n

    def _flags(self) -> Flags:
        return [0] * self._n if self._small else bytearray(self._n)

    def _weights(self, cost: np.ndarray) -> Floats:
        rows, cols = self._rows, self._cols
        arr = np.asarray(cost, dtype=np.float64)
        if arr.shape != (rows, cols):
            raise ValueError(f"cost array has shape {arr.shape}, the grid is {(rows, cols)}")
        if not np.all(np.isfinite(arr)) or np.any(arr < 1.0):
            raise ValueError("cost multipliers must be finite and ≥ 1")
        padded = np.full((rows + 2, cols + 2), float(WEIGHT_STEP))
        padded[1:-1, 1:-1] = np.round(arr * WEIGHT_STEP)
        if not self._small:
            q = self._floats(_UNIT_W)
            np.frombuffer(q, dtype=np.float64)[:] = padded.ravel()  # type: ignore[call-overload]
            return q
        # Share one float object per distinct value: maps have few distinct multipliers.
        values, inverse = np.unique(padded.ravel(), return_inverse=True)
        vals = values.tolist()
        return [vals[i] for i in inverse.tolist()]

    def _ensure_q(self) -> Floats:
        if self._q is None:
            self._q = self._floats(_UNIT_W)
        return self._q

    def _step_cost(self, a: int, b: int) -> float:
        blocked = self._blocked
        q = self._ensure_q()
        if blocked[a] or blocked[b]:
            return INF
        d = b - a
        w = self._w
        if d in (1, -1, w, -w):
            return STRAIGHT * (q[a] + q[b])
        if d in (w + 1, w - 1, -w + 1, -w - 1):
            dr = w if d > 0 else -w
            if blocked[a + dr] or blocked[a + d - dr]:
                return INF
            return DIAGONAL * (q[a] + q[b])
        return INF

    def _catch_up_start(self) -> None:
        # km grows by the heuristic distance walked instead of re-keying the queue.
        if self._start != self._last:
            self._km += self._h(self._last, self._start)
            self._last = self._start

    def _push(self, s: int) -> None:
        """Queue ``s`` with its current key if it is inconsistent."""
        gs = self._g[s]
        rs = self._rhs[s]
        if gs != rs:
            m = rs if rs < gs else gs
            heapq.heappush(self._heap, (m + self._h(self._start, s) + self._km, m, s))

    def _refresh(self, s: int) -> None:
        """Make a dirty cell's ``rhs`` exact again and queue it if it is inconsistent."""
        self._dirty[s] = 0
        if s != self._goal:
            self._rhs[s] = self._min_succ(s)
        self._push(s)

    def _initialise(self) -> None:
        self._initialised = True
        seed = self._seed
        if seed is None:
            seed = (self._n - sum(self._blocked)) > SEED_MIN_CELLS
        if seed:
            self._seed_with_dijkstra()
        else:
            self._g = self._floats(INF)
            self._rhs = self._floats(INF)
            goal = self._goal
            self._rhs[goal] = 0.0
            # Queued even when blocked: it must settle (g = 0) if it is freed later.
            self._heap.append((self._h(self._start, goal), 0.0, goal))
        self._dirty = self._flags()
        self._ensure_q()

    def _seed_with_dijkstra(self) -> None:
        goal = self._goal
        self.stats["seeded"] = True
        self._heap = []
        self._km = 0.0
        self._last = self._start
        if self._blocked[goal]:
            self._g = self._floats(INF)
            self._rhs = self._floats(INF)
            self._g[goal] = self._rhs[goal] = 0.0
            return
        dist = self._seed_distances()
        self.stats["seeded_cells"] = self.stats["last_seeded"] = int(np.isfinite(dist).sum())
        dist[goal] = 0.0
        if self._small:
            g: Floats = dist.tolist()
        else:
            g = self._floats(0.0)
            np.frombuffer(g, dtype=np.float64)[:] = dist  # type: ignore[call-overload]
        del dist
        self._g = g
        self._rhs = g[:]

    def _seed_distances(self) -> np.ndarray:
        """Exact cost-to-goal of every cell by one scipy Dijkstra (``inf`` where unreachable).

        The CSR graph has one entry per undirected edge, written straight into its final int32 /
        float64 arrays one direction at a time, so the only big temporaries are a few per-cell
        masks; scipy adds its transposed copy and the distance array.
        """
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        n = self._n
        w = self._w
        free = np.zeros(n + 1, dtype=bool)  # one spare cell so every shifted slice fits
        if self._small:
            free[:n] = np.asarray(self._blocked, dtype=np.uint8) == 0
        else:
            free[:n] = np.frombuffer(self._blocked, dtype=np.uint8) == 0  # type: ignore[call-overload]
        # Sources: the interior rows; all of their neighbours lie inside [0, n].
        lo, hi = w, n - w

        def at(k: int) -> np.ndarray:  # free[u + k] for u in [lo, hi)
            return free[lo + k : hi + k]

        base = at(0)
        # Forward neighbours in increasing offset order, so every CSR row comes out sorted.
        forward = (
            (1, STRAIGHT, base & at(1)),
            (w - 1, DIAGONAL, base & at(w - 1) & at(-1) & at(w)),
            (w, STRAIGHT, base & at(w)),
            (w + 1, DIAGONAL, base & at(w + 1) & at(1) & at(w)),
        )
        del base
        counts = np.zeros(n, dtype=np.int32)
        for _, _, mask in forward:
            counts[lo:hi] += mask
        indptr = np.zeros(n + 1, dtype=np.int32)
        np.cumsum(counts, out=indptr[1:])
        del counts
        nnz = int(indptr[-1])
        indices = np.empty(nnz, dtype=np.int32)
        data = np.empty(nnz, dtype=np.float64)
        fill = indptr[lo:hi].copy()  # next free slot of each source row
        q = None
        if not self._uniform:
            q = np.asarray(self._q, dtype=np.float64)
        for off, length, mask in forward:
            rows = np.flatnonzero(mask).astype(np.int32)
            pos = fill[rows]
            indices[pos] = rows + (lo + off)
            if q is None:
                data[pos] = length * (2 * _UNIT_W)
            else:
                data[pos] = length * (q[rows + lo] + q[rows + (lo + off)])
            fill[rows] += 1
            del rows, pos
        del fill, forward, q
        graph = csr_matrix((data, indices, indptr), shape=(n, n))
        del data, indices, indptr
        dist = dijkstra(graph, directed=False, indices=self._goal)
        del graph
        return np.asarray(dist, dtype=np.float64)

    def _apply(self, changes: dict[int, tuple[int, float]]) -> int:
        """Change cells, then make ``rhs`` exact on every cell whose out-edges may have changed.

        An edge's cost depends on its two cells and, for a diagonal, its two corner cells, so the
        tails of all changed edges lie in the 8-neighbourhood of the changed cells. Recomputing
        ``rhs`` there outright (one unrolled min over 8 successors each) is cheaper in CPython
        than sorting out, edge by edge, which of the 12 edges around a cell got dearer and
        whether ``rhs`` came through it, and it leaves no cell dirty.
        """
        blocked = self._blocked
        q = self._ensure_q()
        todo = [(i, b, qi) for i, (b, qi) in changes.items() if blocked[i] != b or q[i] != qi]
        if not todo:
            return 0
        self._uniform = self._uniform and all(qi == _UNIT_W for _, _, qi in todo)
        for i, b, qi in todo:
            blocked[i] = b
            q[i] = qi
        if not self._initialised:
            return len(todo)
        self._catch_up_start()
        w = self._w
        around = (0, 1, -1, w, -w, w + 1, w - 1, -w + 1, -w - 1)
        affected = {i + d for i, _, _ in todo for d in around}
        affected.discard(self._goal)
        g = self._g
        rhs = self._rhs
        dirty = self._dirty
        heap = self._heap
        heappush = heapq.heappush
        min_succ = self._min_succ
        km = self._km
        sr, sc = divmod(self._start, w)
        hs = _HS
        hk = _HK
        for s in affected:
            dirty[s] = 0
            rhs[s] = rs = min_succ(s)
            gs = g[s]
            if gs == rs:
                continue
            m = rs if rs < gs else gs
            r, c = divmod(s, w)
            dr = r - sr if r > sr else sr - r
            dc = c - sc if c > sc else sc - c
            heappush(heap, (m + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, m, s))
        return len(todo)

    def _min_succ(self, s: int) -> float:
        """``min over successors s' of c(s, s') + g(s')``, unrolled; ``inf`` for a blocked cell."""
        blocked = self._blocked
        if blocked[s]:
            return INF
        g = self._g
        q = self._q
        assert q is not None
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

    def _compute_shortest_path(self) -> None:
        # Everything the loop touches is a local: attribute lookups cost as much as the work.
        g = self._g
        rhs = self._rhs
        dirty = self._dirty
        heap = self._heap
        blocked = self._blocked
        q = self._q
        assert q is not None
        uniform = self._uniform
        heappush = heapq.heappush
        heappop = heapq.heappop
        start = self._start
        goal = self._goal
        km = self._km
        w = self._w
        sr, sc = divmod(start, w)
        straight = self._straight
        diag = self._diag
        hs = _HS
        hk = _HK
        cst = STRAIGHT
        cdg = DIAGONAL
        c_s = STRAIGHT * 2 * _UNIT_W
        c_d = DIAGONAL * 2 * _UNIT_W
        expanded = 0
        while heap:
            top = heap[0]
            gs = g[start]
            if gs == rhs[start]:  # the start is never dirty
                ks = gs + km
                t1 = top[0]
                if t1 > ks or (t1 == ks and top[1] >= gs):
                    break
            k1, k2, u = heappop(heap)
            gu = g[u]
            if dirty[u]:
                # Its rhs is a lower bound: recompute it now (min_succ, unrolled inline).
                dirty[u] = 0
                ru = INF
                if not blocked[u]:
                    qu = q[u]
                    n = u + w
                    so = u - w
                    e = u + 1
                    wst = u - 1
                    bn = blocked[n]
                    be = blocked[e]
                    bs = blocked[so]
                    bw = blocked[wst]
                    if not bn:
                        ru = g[n] + cst * (qu + q[n])
                    if not be:
                        v = g[e] + cst * (qu + q[e])
                        if v < ru:
                            ru = v
                    if not bs:
                        v = g[so] + cst * (qu + q[so])
                        if v < ru:
                            ru = v
                    if not bw:
                        v = g[wst] + cst * (qu + q[wst])
                        if v < ru:
                            ru = v
                    if not (bn or be) and not blocked[n + 1]:
                        v = g[n + 1] + cdg * (qu + q[n + 1])
                        if v < ru:
                            ru = v
                    if not (bn or bw) and not blocked[n - 1]:
                        v = g[n - 1] + cdg * (qu + q[n - 1])
                        if v < ru:
                            ru = v
                    if not (bs or be) and not blocked[so + 1]:
                        v = g[so + 1] + cdg * (qu + q[so + 1])
                        if v < ru:
                            ru = v
                    if not (bs or bw) and not blocked[so - 1]:
                        v = g[so - 1] + cdg * (qu + q[so - 1])
                        if v < ru:
                            ru = v
                rhs[u] = ru
            else:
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
                # Over-consistent: settle g and offer it to every predecessor. A predecessor
                # whose g is at or below the offer keeps its key (and its queue entry).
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
                        dirty[s] = 0  # a lower bound undercut is exact (see the module doc)
                        gs = g[s]
                        if gs <= cs:
                            continue
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(
                            heap, (cs + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, cs, s)
                        )
                    for off, a, b in diag:
                        s = u + off
                        if blocked[s] or cd >= rhs[s] or blocked[u + a] or blocked[u + b]:
                            continue
                        rhs[s] = cd
                        dirty[s] = 0
                        gs = g[s]
                        if gs <= cd:
                            continue
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(
                            heap, (cd + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, cd, s)
                        )
                else:
                    qu = q[u]
                    for off in straight:
                        s = u + off
                        if blocked[s]:
                            continue
                        cand = ru + cst * (qu + q[s])
                        if cand >= rhs[s]:
                            continue
                        rhs[s] = cand
                        dirty[s] = 0
                        gs = g[s]
                        if gs <= cand:
                            continue
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(
                            heap, (cand + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, cand, s)
                        )
                    for off, a, b in diag:
                        s = u + off
                        if blocked[s] or blocked[u + a] or blocked[u + b]:
                            continue
                        cand = ru + cdg * (qu + q[s])
                        if cand >= rhs[s]:
                            continue
                        rhs[s] = cand
                        dirty[s] = 0
                        gs = g[s]
                        if gs <= cand:
                            continue
                        r, c = divmod(s, w)
                        dr = r - sr if r > sr else sr - r
                        dc = c - sc if c > sc else sc - c
                        heappush(
                            heap, (cand + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, cand, s)
                        )
            else:
                # Under-consistent: forget g. A predecessor whose rhs came through u is marked
                # dirty instead of recomputed; queued (with its unchanged key) only if it looked
                # consistent, since an inconsistent cell already has an entry no later than that.
                g[u] = INF
                if not blocked[u]:
                    qu = q[u]
                    for off in straight:
                        s = u + off
                        if blocked[s] or dirty[s] or s == goal:
                            continue
                        rs = rhs[s]
                        if rs != gu + (c_s if uniform else cst * (qu + q[s])):
                            continue
                        if s == start:
                            self._refresh(s)
                            continue
                        dirty[s] = 1
                        if g[s] == rs:
                            r, c = divmod(s, w)
                            dr = r - sr if r > sr else sr - r
                            dc = c - sc if c > sc else sc - c
                            heappush(
                                heap, (rs + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, rs, s)
                            )
                    for off, a, b in diag:
                        s = u + off
                        if blocked[s] or dirty[s] or s == goal:
                            continue
                        rs = rhs[s]
                        if (
                            rs != gu + (c_d if uniform else cdg * (qu + q[s]))
                            or blocked[u + a]
                            or blocked[u + b]
                        ):
                            continue
                        if s == start:
                            self._refresh(s)
                            continue
                        dirty[s] = 1
                        if g[s] == rs:
                            r, c = divmod(s, w)
                            dr = r - sr if r > sr else sr - r
                            dc = c - sc if c > sc else sc - c
                            heappush(
                                heap, (rs + (dc * hs + dr * hk if dr < dc else dr * hs + dc * hk) + km, rs, s)
                            )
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
        assert q is not None
        w = self._w
        cst = STRAIGHT
        cdg = DIAGONAL
        path = [start]
        u = start
        prev = 0  # offset of the previous step; it is tried first so ties keep walking straight
        # g falls by at least one step's cost per step, so a longer walk means a broken state.
        for _ in range(self._n):
            if u == goal:
                out = []
                for i in path:
                    r, c = divmod(i, w)
                    out.append((r - 1, c - 1))
                return out
            qu = q[u]
            n = u + w
            so = u - w
            e = u + 1
            wst = u - 1
            bn = blocked[n]
            be = blocked[e]
            bs = blocked[so]
            bw = blocked[wst]
            best = INF
            step = 0
            if prev:
                t = u + prev
                if not blocked[t]:
                    if prev in (1, -1, w, -w):
                        best = g[t] + cst * (qu + q[t])
                        step = prev
                    elif (
                        not blocked[u + (w if prev > 0 else -w)] and not blocked[t - (w if prev > 0 else -w)]
                    ):
                        best = g[t] + cdg * (qu + q[t])
                        step = prev
            # Then E, W, N, S and the diagonals, in the order of self._steps.
            if not be:
                v = g[e] + cst * (qu + q[e])
                if v < best:
                    best = v
                    step = 1
            if not bw:
                v = g[wst] + cst * (qu + q[wst])
                if v < best:
                    best = v
                    step = -1
            if not bn:
                v = g[n] + cst * (qu + q[n])
                if v < best:
                    best = v
                    step = w
            if not bs:
                v = g[so] + cst * (qu + q[so])
                if v < best:
                    best = v
                    step = -w
            if not (bn or be) and not blocked[n + 1]:
                v = g[n + 1] + cdg * (qu + q[n + 1])
                if v < best:
                    best = v
                    step = w + 1
            if not (bn or bw) and not blocked[n - 1]:
                v = g[n - 1] + cdg * (qu + q[n - 1])
                if v < best:
                    best = v
                    step = w - 1
            if not (bs or be) and not blocked[so + 1]:
                v = g[so + 1] + cdg * (qu + q[so + 1])
                if v < best:
                    best = v
                    step = -w + 1
            if not (bs or bw) and not blocked[so - 1]:
                v = g[so - 1] + cdg * (qu + q[so - 1])
                if v < best:
                    best = v
                    step = -w - 1
            if not best < INF:
                return []
            u += step
            path.append(u)
            prev = step
        return []
