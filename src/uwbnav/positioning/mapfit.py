"""What the floor plan says about positions and radio links: free space, walls, line of sight.

Pure: plain numpy grids in the cell convention of docs/formats.md (``[row, col]``, row 0 at the
bottom, ``origin`` = lower-left corner, outside the grid = solid), no map loader, no config.
The daemon builds a :class:`FreeSpace` from the map it already holds (``FreeSpace.from_grid``)
and hands it to the :class:`~uwbnav.positioning.Positioner`, which then

* never reports a position inside a wall or off the map (:meth:`FreeSpace.constrain`: the
  nearest allowed point, and never through a wall from the previous estimate);
* knows which anchor links the plan says cross walls (:meth:`FreeSpace.wall_m`), to weight,
  de-bias and gate those ranges, and to ask the bridge for anchors in line of sight.

Two grids, because walls and furniture differ for both questions. A wall is never a place to
stand and always attenuates and delays the radio signal. Furniture is not a place to stand
either, but a tag on the head leans over a table edge, a map's furniture may be out of date
(someone moved the bench), and a head-height tag sees over beds and tables to ceiling anchors;
so a fix may lie up to ``lean_m`` inside furniture, and furniture does not count as a wall for
the radio. Without a separate wall grid every obstacle cell is a wall (the safe reading of a
plain ROS map).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

#: How far a fix may lie inside furniture (not walls): a head over a table edge or a bed.
LEAN_M = 0.2

#: Sampling step of the link test along a tag→anchor line, as a share of a cell.
_LINK_STEP_CELLS = 0.5

#: Wall cells this close to an anchor do not count: anchors hang on walls.
ANCHOR_CLEARANCE_M = 0.3

#: Cells this close to the map's edge do not count for radio links: the outer walls the
#: anchors hang on, which a ray to a corner anchor runs along without passing through.
SHELL_M = 0.15


@dataclass
class FreeSpace:
    """Where a person can be, and where the walls are, on one floor plan.

    :param blocked: bool ``[row, col]``, True = obstacle (walls and furniture), as the map says.
    :param resolution_m: cell size.
    :param origin_xy: lower-left corner of the grid in map metres.
    :param walls: bool grid of the same shape, True = wall (blocks the radio, never stood in);
        ``None``: every obstacle cell is a wall.
    :param lean_m: how far a position may lie inside furniture (not walls).
    """

    blocked: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)
    walls: np.ndarray | None = None
    lean_m: float = LEAN_M
    _allowed: np.ndarray = field(init=False, repr=False)
    _near: np.ndarray = field(init=False, repr=False)
    _link_cache: dict[tuple[int, int, str], tuple[float, int]] = field(
        init=False, repr=False, default_factory=dict
    )
    _wall_grids: dict[tuple[str, float, float], np.ndarray] = field(
        init=False, repr=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        self.blocked = np.asarray(self.blocked, dtype=bool)
        if self.blocked.ndim != 2 or 0 in self.blocked.shape:
            raise ValueError(f"free space needs a non-empty 2-D grid, got shape {self.blocked.shape}")
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise ValueError(f"resolution must be > 0 m, got {self.resolution_m!r}")
        walls = self.blocked if self.walls is None else np.asarray(self.walls, dtype=bool)
        if walls.shape != self.blocked.shape:
            raise ValueError(f"wall grid {walls.shape} does not match the map grid {self.blocked.shape}")
        self.walls = walls & self.blocked
        free = ~self.blocked
        if not free.any():
            raise ValueError("the map has no free cell")
        # Furniture cells within lean_m of free space are allowed too (a head over a table edge).
        dist_to_free = ndimage.distance_transform_edt(~free) * self.resolution_m
        allowed = free | (~self.walls & (dist_to_free <= self.lean_m))
        self._allowed = allowed
        # The same, padded with one disallowed cell all round and flattened: a vectorised
        # look-up is then one clip and one gather, whatever the points (allowed_many).
        self._allowed_pad = np.pad(allowed, 1, constant_values=False).ravel()
        # For every cell, the index of the nearest allowed cell (itself when allowed): O(1)
        # projection per update, which keeps a range update well under a millisecond.
        _, idx = ndimage.distance_transform_edt(~allowed, return_indices=True)
        self._near = idx.astype(np.int32)
        # Distance from each cell to the nearest wall or the map's edge (m): most moves between
        # two updates are far shorter, and then no wall can lie on them (first_wall_on).
        edged = np.pad(~self.walls, 1, constant_values=False)
        self._wall_dist = ndimage.distance_transform_edt(edged)[1:-1, 1:-1] * self.resolution_m
        self._link_cache = {}
        self._wall_grids = {}

    @classmethod
    def from_grid(
        cls,
        blocked: np.ndarray,
        resolution_m: float,
        origin_xy: tuple[float, float] = (0.0, 0.0),
        walls: np.ndarray | None = None,
    ) -> FreeSpace:
        """The free space of an obstacle grid (and, when known, its walls-only grid)."""
        return cls(
            np.asarray(blocked, dtype=bool),
            float(resolution_m),
            (float(origin_xy[0]), float(origin_xy[1])),
            walls,
        )

    # ---- cells ---------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.blocked.shape  # type: ignore[return-value]

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, col) containing a point (may be off the grid)."""
        return (
            math.floor((y_m - self.origin_xy[1]) / self.resolution_m),
            math.floor((x_m - self.origin_xy[0]) / self.resolution_m),
        )

    def _inside(self, r: int, c: int) -> bool:
        rows, cols = self.shape
        return 0 <= r < rows and 0 <= c < cols

    def allowed(self, x_m: float, y_m: float) -> bool:
        """True when a position may be reported here (free, or a lean's depth into furniture)."""
        r, c = self.cell_of(x_m, y_m)
        return self._inside(r, c) and bool(self._allowed[r, c])

    def in_wall(self, x_m: float, y_m: float) -> bool:
        """True inside a wall cell or off the map."""
        r, c = self.cell_of(x_m, y_m)
        if not self._inside(r, c):
            return True
        assert self.walls is not None
        return bool(self.walls[r, c])

    # ---- positions -----------------------------------------------------------------------------
    def nearest_allowed(self, x_m: float, y_m: float) -> tuple[float, float]:
        """The closest point of an allowed cell (the point itself when it is allowed)."""
        rows, cols = self.shape
        r, c = self.cell_of(x_m, y_m)
        rc, cc = min(max(r, 0), rows - 1), min(max(c, 0), cols - 1)
        if (rc, cc) == (r, c) and self._allowed[r, c]:
            return (x_m, y_m)
        nr, nc = int(self._near[0, rc, cc]), int(self._near[1, rc, cc])
        return self._clamp_into(nr, nc, x_m, y_m)

    def _clamp_into(self, r: int, c: int, x_m: float, y_m: float) -> tuple[float, float]:
        """The point of cell (r, c) closest to (x, y), kept a hair inside the cell."""
        res = self.resolution_m
        ox, oy = self.origin_xy
        eps = res * 0.02
        x0, y0 = ox + c * res, oy + r * res
        return (min(max(x_m, x0 + eps), x0 + res - eps), min(max(y_m, y0 + eps), y0 + res - eps))

    def first_wall_on(self, p0: tuple[float, float], p1: tuple[float, float]) -> tuple[float, float] | None:
        """The last allowed point before the segment p0→p1 enters a wall (None: no wall on it).

        A person does not walk through a wall between two range updates: an estimate that
        would is stopped at it (doorways are free cells, so they are not walls).
        """
        dx, dy = p1[0] - p0[0], p1[1] - p0[1]
        length = math.hypot(dx, dy)
        if length == 0.0:
            return None
        r0, c0 = self.cell_of(*p0)
        if self._inside(r0, c0) and self._wall_dist[r0, c0] > length + 1.5 * self.resolution_m:
            return None  # the nearest wall is further than the whole move
        n = max(2, math.ceil(length / (self.resolution_m * 0.25)))
        s = np.arange(1, n + 1) / n
        xs = p0[0] + s * dx
        ys = p0[1] + s * dy
        rows = np.floor((ys - self.origin_xy[1]) / self.resolution_m).astype(int)
        cols = np.floor((xs - self.origin_xy[0]) / self.resolution_m).astype(int)
        nr, nc = self.shape
        inside = (rows >= 0) & (rows < nr) & (cols >= 0) & (cols < nc)
        hit = ~inside
        assert self.walls is not None
        hit[inside] = self.walls[rows[inside], cols[inside]]
        if not hit.any():
            return None
        k = int(np.argmax(hit))
        back = 0.0 if k == 0 else float(s[k - 1])
        return (p0[0] + back * dx, p0[1] + back * dy)

    def constrain(
        self, x_m: float, y_m: float, prev_xy: tuple[float, float] | None = None
    ) -> tuple[float, float, float]:
        """(x, y, moved_m): the position kept out of walls, off-map space and deep furniture.

        With ``prev_xy`` (the previous constrained estimate) the move is also stopped at the
        first wall in its way, so an estimate cannot tunnel into the next room; a track that
        really is on the wrong side is caught by the filter's jump test, not here.
        """
        x, y = x_m, y_m
        if prev_xy is not None and self.allowed(*prev_xy):
            stop = self.first_wall_on(prev_xy, (x, y))
            if stop is not None:
                x, y = stop
        if not self.allowed(x, y):
            x, y = self.nearest_allowed(x, y)
        return x, y, math.hypot(x - x_m, y - y_m)

    # ---- radio links ---------------------------------------------------------------------------
    def wall_m(self, xy: tuple[float, float], anchor_id: str, anchor_xy: tuple[float, float]) -> float:
        """Metres of wall the floor-plan line from ``xy`` to an anchor crosses (0 = line of sight).

        Wall cells within :data:`ANCHOR_CLEARANCE_M` of the anchor (it hangs on one) and within
        :data:`SHELL_M` of the map's edge do not count. Cached per (cell, anchor): the answer
        cannot change within a cell by more than a cell's worth of wall.
        """
        return self.link(xy, anchor_id, anchor_xy)[0]

    def walls_crossed(self, xy: tuple[float, float], anchor_id: str, anchor_xy: tuple[float, float]) -> int:
        """How many separate walls the line from ``xy`` to an anchor crosses (signal loss is per wall)."""
        return self.link(xy, anchor_id, anchor_xy)[1]

    def link(
        self, xy: tuple[float, float], anchor_id: str, anchor_xy: tuple[float, float]
    ) -> tuple[float, int]:
        """(wall metres, walls crossed) on the line from ``xy`` to an anchor; see :meth:`wall_m`."""
        r, c = self.cell_of(*xy)
        key = (r, c, anchor_id)
        got = self._link_cache.get(key)
        if got is not None:
            return got
        if len(self._link_cache) > 200_000:  # bounded memory on a long day
            self._link_cache.clear()
        res = self.resolution_m
        ox, oy = self.origin_xy
        cx, cy = ox + (c + 0.5) * res, oy + (r + 0.5) * res
        ax, ay = anchor_xy
        dx, dy = ax - cx, ay - cy
        d = math.hypot(dx, dy)
        keep = d - ANCHOR_CLEARANCE_M
        out = (0.0, 0)
        if keep > 0.0:
            n = max(2, math.ceil(keep / (res * _LINK_STEP_CELLS)))
            s = (np.arange(n) + 0.5) / n * (keep / d)
            xs = cx + s * dx
            ys = cy + s * dy
            rows = np.floor((ys - oy) / res).astype(int)
            cols = np.floor((xs - ox) / res).astype(int)
            nr, nc = self.shape
            x1, y1 = ox + nc * res, oy + nr * res
            inside = (
                (rows >= 0) & (rows < nr) & (cols >= 0) & (cols < nc)
                & (xs > ox + SHELL_M) & (xs < x1 - SHELL_M) & (ys > oy + SHELL_M) & (ys < y1 - SHELL_M)
            )  # fmt: skip
            assert self.walls is not None
            hit = np.zeros(n, dtype=bool)
            hit[inside] = self.walls[rows[inside], cols[inside]]
            runs = int(np.count_nonzero(np.diff(hit.astype(np.int8)) == 1) + int(hit[0]))
            out = (int(hit.sum()) * keep / n, runs)
        self._link_cache[key] = out
        return out

    # ---- vectorised look-ups for the particle filter -------------------------------------------
    def allowed_many(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """:meth:`allowed` for arrays of points (bool array)."""
        inv = 1.0 / self.resolution_m
        nr, nc = self.shape
        # +1 for the padding; truncation is floor here, as everything below 1 lands in padding.
        # (np.minimum/np.maximum: np.clip's Python wrapper costs more than the arithmetic.)
        rows = ((ys - self.origin_xy[1]) * inv + 1.0).astype(np.int64)
        cols = ((xs - self.origin_xy[0]) * inv + 1.0).astype(np.int64)
        np.minimum(np.maximum(rows, 0, out=rows), nr + 1, out=rows)
        np.minimum(np.maximum(cols, 0, out=cols), nc + 1, out=cols)
        rows *= nc + 2
        rows += cols
        return self._allowed_pad.take(rows)

    def wall_m_many(
        self, xs: np.ndarray, ys: np.ndarray, anchor_id: str, anchor_xy: tuple[float, float]
    ) -> np.ndarray:
        """:meth:`wall_m` for arrays of points, from a per-anchor grid of :data:`WALL_GRID_M` cells.

        The grid is built on first use of an anchor (vectorised ray marching from every coarse
        cell centre, the same exclusions as :meth:`link`; ~0.1 s for a 40 m floor) and kept, so
        a particle filter pays one gather per range.
        """
        key = (anchor_id, float(anchor_xy[0]), float(anchor_xy[1]))
        grid = self._wall_grids.get(key)
        if grid is None:
            grid = self._wall_grid(anchor_xy)
            self._wall_grids[key] = grid
        gr, gc = grid.shape
        # Truncation instead of floor: only points left of or below the grid differ, and the
        # clip puts those in the first row or column either way.
        rows = ((ys - self.origin_xy[1]) * (1.0 / WALL_GRID_M)).astype(np.int64)
        cols = ((xs - self.origin_xy[0]) * (1.0 / WALL_GRID_M)).astype(np.int64)
        np.minimum(np.maximum(rows, 0, out=rows), gr - 1, out=rows)
        np.minimum(np.maximum(cols, 0, out=cols), gc - 1, out=cols)
        rows *= gc
        rows += cols
        return grid.ravel().take(rows)

    def wall_m_at(self, x_m: float, y_m: float, anchor_id: str, anchor_xy: tuple[float, float]) -> float:
        """:meth:`wall_m_many` for one point, without array overhead (the EKF's per-range look-up)."""
        key = (anchor_id, float(anchor_xy[0]), float(anchor_xy[1]))
        grid = self._wall_grids.get(key)
        if grid is None:
            grid = self._wall_grid(anchor_xy)
            self._wall_grids[key] = grid
        r = min(max(math.floor((y_m - self.origin_xy[1]) / WALL_GRID_M), 0), grid.shape[0] - 1)
        c = min(max(math.floor((x_m - self.origin_xy[0]) / WALL_GRID_M), 0), grid.shape[1] - 1)
        return float(grid[r, c])

    def _wall_grid(self, anchor_xy: tuple[float, float]) -> np.ndarray:
        """Wall metres from every coarse cell centre to the anchor (float32 grid).

        Built outwards from the anchor in rings: a cell's value is the value of the cell
        :data:`_GRID_BACK_M` nearer the anchor on its own line plus the wall sampled on that
        short piece. The nearer cell always lies in an earlier ring, so each ring is one array
        operation and the whole grid costs a few samples per cell (tens of ms for a 40 m floor)
        instead of a full line per cell.
        """
        res = self.resolution_m
        ox, oy = self.origin_xy
        nr, nc = self.shape
        w, h = nc * res, nr * res
        g = WALL_GRID_M
        gr, gc = max(1, math.ceil(h / g)), max(1, math.ceil(w / g))
        cy = oy + (np.arange(gr) + 0.5) * g
        cx = ox + (np.arange(gc) + 0.5) * g
        px, py = np.meshgrid(cx, cy)
        px, py = px.ravel(), py.ravel()
        ax, ay = anchor_xy
        d = np.hypot(ax - px, ay - py)
        assert self.walls is not None
        walls = self.walls
        x1, y1 = ox + w, oy + h
        out = np.zeros(px.shape, dtype=np.float32)
        ring = np.floor(d / _GRID_RING_M).astype(np.int64)
        order = np.argsort(ring, kind="stable")
        bounds = np.searchsorted(ring[order], np.arange(int(ring.max()) + 2))
        m = _GRID_SAMPLES
        frac = (np.arange(m) + 0.5) / m
        for k in range(len(bounds) - 1):
            idx = order[bounds[k] : bounds[k + 1]]
            if idx.size == 0:
                continue
            x, y, dd = px[idx], py[idx], d[idx]
            back = np.minimum(_GRID_BACK_M, dd)
            u = np.where(dd > 0, back / np.maximum(dd, 1e-9), 0.0)
            qx, qy = x + u * (ax - x), y + u * (ay - y)  # the point nearer the anchor
            base = np.zeros(idx.size, dtype=np.float32)
            far = dd > _GRID_BACK_M
            if far.any():
                qr = np.clip(((qy[far] - oy) / g).astype(np.int64), 0, gr - 1)
                qc = np.clip(((qx[far] - ox) / g).astype(np.int64), 0, gc - 1)
                base[far] = out[qr * gc + qc]
            sx = x[:, None] + frac[None, :] * (qx - x)[:, None]
            sy = y[:, None] + frac[None, :] * (qy - y)[:, None]
            ok = (sx > ox + SHELL_M) & (sx < x1 - SHELL_M) & (sy > oy + SHELL_M) & (sy < y1 - SHELL_M)
            ok &= np.hypot(ax - sx, ay - sy) > ANCHOR_CLEARANCE_M
            rows = np.clip(((sy - oy) / res).astype(np.int64), 0, nr - 1)
            cols = np.clip(((sx - ox) / res).astype(np.int64), 0, nc - 1)
            hit = (ok & walls[rows, cols]).sum(axis=1)
            out[idx] = base + hit * (back / m)
        return out.reshape(gr, gc)


#: Cell size of the per-anchor wall grids of :meth:`FreeSpace.wall_m_many`.
WALL_GRID_M = 0.2
#: Ring width and step back towards the anchor of the grid construction: the step back must
#: exceed a ring plus half a cell diagonal so that the nearer cell lies in an earlier ring.
_GRID_RING_M = 0.25
_GRID_BACK_M = 0.4
#: Wall samples per step back (every 5 cm of a 0.4 m piece: a 0.2 m wall is never missed).
_GRID_SAMPLES = 8


def free_space_for_map(navmap: object) -> FreeSpace:
    """The :class:`FreeSpace` of a loaded map (``uwbnav.planning.NavMap``).

    Walls come from the map's ``layout.yaml`` when one lies beside the map file and renders to
    exactly this grid (the bundled maps: :meth:`Layout.render_structure`); otherwise every
    obstacle cell counts as a wall, the safe reading of a plain ROS map.
    """
    grid = np.asarray(navmap.grid, dtype=bool)
    res = float(navmap.resolution_m)
    origin = getattr(navmap, "origin_xy", (0.0, 0.0))
    walls = None
    path = getattr(navmap, "path", None)
    if path is not None:
        from pathlib import Path

        lp = Path(path).parent / "layout.yaml"
        if lp.is_file():
            try:
                from uwbnav.planning import Layout

                layout = Layout.load(lp)
                if np.array_equal(np.asarray(layout.render(), dtype=bool), grid):
                    walls = np.asarray(layout.render_structure(), dtype=bool)
            except (OSError, ValueError):
                walls = None  # an unreadable layout: every obstacle is a wall
    return FreeSpace.from_grid(grid, res, (float(origin[0]), float(origin[1])), walls)
