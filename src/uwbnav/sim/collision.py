"""The simulated world's ground truth of what is solid, and the collision test.

:class:`Occupancy` is the *true* floor: a boolean grid ``blocked[row, col]`` in the docs/formats.md
cell convention (row 0 at the bottom, ``origin`` the lower-left corner). Outside the grid counts
as solid (the room's walls). The world's occupancy is independent of the map the daemon uses:
in the ``rearranged`` scenario they differ on purpose.

A collision is the user's true body circle (radius from config) touching a blocked cell: the
closest point of the cell's square lies closer to the body centre than the radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Walls reach the ceiling: they block every radio path through them.
WALL_HEIGHT_M = 3.0
#: Typical heights by furniture kind. A head-mounted tag (~1.7 m) and ceiling-corner anchors
#: (~2.4 m) see over tables and chairs; tall cabinets are in the way.
FURNITURE_HEIGHT_M = {"table": 0.75, "desk": 0.75, "chair": 0.9, "sofa": 0.9, "shelf": 1.8, "cabinet": 1.9}
DEFAULT_FURNITURE_HEIGHT_M = 1.2


@dataclass(frozen=True)
class Occupancy:
    """A boolean obstacle grid in map coordinates (True = solid)."""

    blocked: np.ndarray  # bool, [row, col]
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)
    #: Height (m) of what stands in each cell, for radio line of sight; None: every solid cell is
    #: a full-height wall.
    height_m: np.ndarray | None = None

    @classmethod
    def from_navmap(cls, navmap: Any) -> Occupancy:
        """The occupancy of a :class:`uwbnav.planning.NavMap` (its raw, un-inflated grid)."""
        grid = navmap.grid
        arr = getattr(grid, "blocked", None)
        if arr is None:
            arr = getattr(grid, "array", None)
        if arr is None:
            arr = grid
        return cls(
            blocked=np.asarray(arr, dtype=bool).copy(),
            resolution_m=float(navmap.resolution_m),
            origin_xy=(float(navmap.origin_xy[0]), float(navmap.origin_xy[1])),
        )

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.blocked.shape  # type: ignore[return-value]

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid."""
        ox, oy = self.origin_xy
        rows, cols = self.shape
        return ox, ox + cols * self.resolution_m, oy, oy + rows * self.resolution_m

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (row, col) containing a point (may lie outside the grid)."""
        return (
            math.floor((y_m - self.origin_xy[1]) / self.resolution_m),
            math.floor((x_m - self.origin_xy[0]) / self.resolution_m),
        )

    def cell_centre(self, row: int, col: int) -> tuple[float, float]:
        """World (x, y) of a cell's centre."""
        return (
            self.origin_xy[0] + (col + 0.5) * self.resolution_m,
            self.origin_xy[1] + (row + 0.5) * self.resolution_m,
        )

    def is_blocked_cell(self, row: int, col: int) -> bool:
        """True for a solid cell or one outside the grid."""
        rows, cols = self.shape
        if not (0 <= row < rows and 0 <= col < cols):
            return True
        return bool(self.blocked[row, col])

    def clearance_m(self, x_m: float, y_m: float, search_m: float = 1.0) -> float:
        """Distance from a point to the nearest solid cell edge, capped at ``search_m``."""
        return min(search_m, _nearest_blocked_m(self, x_m, y_m, search_m))

    def with_layout_heights(self, layout: Any) -> Occupancy:
        """This occupancy with heights from a :class:`uwbnav.planning.Layout` of the same room.

        Walls are full height, furniture by kind (:data:`FURNITURE_HEIGHT_M`). Ignored (returned
        unchanged) when the layout does not render to exactly this grid.
        """
        try:
            grid = np.asarray(layout.render(), dtype=bool)
        except Exception:
            return self
        if grid.shape != self.blocked.shape or (grid != self.blocked).any():
            return self
        h = np.where(self.blocked, WALL_HEIGHT_M, 0.0)
        for f in layout.furniture:
            rs, cs = layout._cells(f.rect)
            h[rs, cs] = FURNITURE_HEIGHT_M.get(f.kind, DEFAULT_FURNITURE_HEIGHT_M)
        return Occupancy(self.blocked, self.resolution_m, self.origin_xy, h)


def _nearest_blocked_m(occ: Occupancy, x_m: float, y_m: float, search_m: float) -> float:
    res = occ.resolution_m
    ox, oy = occ.origin_xy
    n = math.ceil(search_m / res) + 1
    r0, c0 = occ.cell_of(x_m, y_m)
    rows = np.arange(r0 - n, r0 + n + 1)
    cols = np.arange(c0 - n, c0 + n + 1)
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    nr, nc = occ.shape
    inside = (rr >= 0) & (rr < nr) & (cc >= 0) & (cc < nc)
    solid = np.ones(rr.shape, dtype=bool)
    solid[inside] = occ.blocked[rr[inside], cc[inside]]
    if not solid.any():
        return math.inf
    # Closest point of each cell square to (x, y): clamp into the square.
    x_lo = ox + cc * res
    y_lo = oy + rr * res
    dx = np.clip(x_m, x_lo, x_lo + res) - x_m
    dy = np.clip(y_m, y_lo, y_lo + res) - y_m
    d = np.hypot(dx, dy)
    return float(d[solid].min())


def body_collides(occ: Occupancy, x_m: float, y_m: float, radius_m: float) -> bool:
    """True when a body circle of ``radius_m`` at (x, y) touches a solid cell (or leaves the grid)."""
    return _nearest_blocked_m(occ, x_m, y_m, radius_m) < radius_m


def segment_blocked_m(
    occ: Occupancy,
    p0: tuple[float, float],
    p1: tuple[float, float],
    *,
    shell_m: float = 0.0,
    z0_m: float | None = None,
    z1_m: float | None = None,
) -> float:
    """Length (m) of the 2-D segment p0→p1 that runs through solid cells inside the grid.

    Sampled at a fifth of a cell, which is plenty for a yes/no line-of-sight test and a rough
    measure of how much furniture a radio path crosses. Points outside the grid, and points
    within ``shell_m`` of its edge, do not count: anchors are mounted on the building's outer
    walls, and a ray to a corner anchor runs along them without passing through them. With the
    heights ``z0_m``/``z1_m`` of the ends and an occupancy with ``height_m``, a cell blocks only
    where the ray passes below the top of what stands there.
    """
    dx = p1[0] - p0[0]
    dy = p1[1] - p0[1]
    length = math.hypot(dx, dy)
    if length == 0.0:
        return 0.0
    step = occ.resolution_m / 5.0
    n = max(2, int(length / step))
    s = (np.arange(n) + 0.5) / n
    xs = p0[0] + s * dx
    ys = p0[1] + s * dy
    rows = np.floor((ys - occ.origin_xy[1]) / occ.resolution_m).astype(int)
    cols = np.floor((xs - occ.origin_xy[0]) / occ.resolution_m).astype(int)
    nr, nc = occ.shape
    inside = (rows >= 0) & (rows < nr) & (cols >= 0) & (cols < nc)
    if shell_m > 0.0:
        x0, x1, y0, y1 = occ.extent_m
        inside &= (xs > x0 + shell_m) & (xs < x1 - shell_m) & (ys > y0 + shell_m) & (ys < y1 - shell_m)
    hits = np.zeros(n, dtype=bool)
    hits[inside] = occ.blocked[rows[inside], cols[inside]]
    if occ.height_m is not None and z0_m is not None and z1_m is not None:
        zs = z0_m + s * (z1_m - z0_m)
        tops = np.zeros(n)
        tops[inside] = occ.height_m[rows[inside], cols[inside]]
        hits &= zs < tops
    return float(hits.sum()) * length / n
