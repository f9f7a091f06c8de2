"""The occupancy grid the planners search: a boolean array ``[row, col]``, row 0 at the bottom.

Frames follow docs/formats.md: ``row = floor((y - origin_y) / resolution)``, ``col = floor((x -
origin_x) / resolution)``, and a cell's centre is at ``origin + (index + 0.5) * resolution``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwbnav.errors import MapError

Cell = tuple[int, int]


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Obstacles on a regular grid; ``blocked[row, col]`` is True where the walker cannot be.

    The array is copied and made read-only on construction, so a grid never changes under a
    planner; planners keep their own working copy and take changes through ``update_cells``.
    """

    blocked: np.ndarray
    resolution_m: float = 0.1
    origin_xy: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        arr = np.array(self.blocked, dtype=bool, copy=True)
        if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise MapError(f"occupancy grid must be a non-empty 2-D array, got shape {arr.shape}")
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise MapError(f"grid resolution must be a positive number of metres, got {self.resolution_m!r}")
        ox, oy = (float(v) for v in self.origin_xy)
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise MapError(f"grid origin must be finite, got {self.origin_xy!r}")
        arr.setflags(write=False)
        object.__setattr__(self, "blocked", arr)
        object.__setattr__(self, "resolution_m", float(self.resolution_m))
        object.__setattr__(self, "origin_xy", (ox, oy))

    @classmethod
    def from_array(
        cls, arr: np.ndarray, resolution: float = 0.1, origin: tuple[float, float] = (0.0, 0.0)
    ) -> OccupancyGrid:
        """Grid from ``arr[row, col]`` (nonzero = obstacle), exactly as given: no inflation."""
        return cls(np.asarray(arr) != 0, float(resolution), (float(origin[0]), float(origin[1])))

    @property
    def resolution(self) -> float:
        """Cell size in metres (the name ``from_array`` takes)."""
        return self.resolution_m

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (int(self.blocked.shape[0]), int(self.blocked.shape[1]))

    def in_bounds(self, cell: Cell) -> bool:
        """True if ``(row, col)`` lies on the grid."""
        r, c = cell
        return 0 <= r < self.blocked.shape[0] and 0 <= c < self.blocked.shape[1]

    def is_blocked(self, cell: Cell) -> bool:
        """True for an obstacle; cells off the grid count as obstacles."""
        return not self.in_bounds(cell) or bool(self.blocked[cell[0], cell[1]])

    def world_to_cell(self, x_m: float, y_m: float) -> Cell:
        """The cell containing the map point (may be off the grid: check ``in_bounds``)."""
        return (
            math.floor((y_m - self.origin_xy[1]) / self.resolution_m),
            math.floor((x_m - self.origin_xy[0]) / self.resolution_m),
        )

    def cell_to_world(self, r: int, c: int) -> tuple[float, float]:
        """Map coordinates of the centre of cell ``(r, c)``."""
        return (
            self.origin_xy[0] + (c + 0.5) * self.resolution_m,
            self.origin_xy[1] + (r + 0.5) * self.resolution_m,
        )
