"""A loaded map: raw obstacles plus its named destinations and UWB anchors, in the map frame."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.errors import MapError
from uwbnav.planning.grid import Cell


@dataclass(frozen=True, slots=True)
class Destination:
    """A named place the walker can choose; ``spoken`` maps a language code to its spoken name."""

    name: str
    x_m: float
    y_m: float
    spoken: dict[str, str] = field(default_factory=dict, compare=False)

    def spoken_name(self, lang: str) -> str:
        """The spoken name in ``lang``, falling back to English, then to ``name``."""
        return self.spoken.get(lang) or self.spoken.get("en") or self.name


@dataclass(eq=False)
class NavMap:
    """Obstacles ``grid[row, col]`` (bool, row 0 = bottom of the plan) and what the map carries.

    ``anchors`` are :class:`uwbnav.anchors.Anchor` (the map file holds them as in ``anchors.json``).
    """

    grid: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)
    destinations: list[Destination] = field(default_factory=list)
    anchors: list[Anchor] = field(default_factory=list)
    path: Path | None = None
    name: str = ""
    doorway_xy: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        self.grid = np.asarray(self.grid, dtype=bool)
        if self.grid.ndim != 2 or 0 in self.grid.shape:
            raise MapError(f"{self.path or 'map'}: grid must be a non-empty 2-D array, got {self.grid.shape}")
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise MapError(f"{self.path or 'map'}: resolution must be > 0 m, got {self.resolution_m!r}")
        self.resolution_m = float(self.resolution_m)
        self.origin_xy = (float(self.origin_xy[0]), float(self.origin_xy[1]))

    @property
    def rows(self) -> int:
        """Number of grid rows (along y)."""
        return int(self.grid.shape[0])

    @property
    def cols(self) -> int:
        """Number of grid columns (along x)."""
        return int(self.grid.shape[1])

    @property
    def width_m(self) -> float:
        """Extent along x in metres."""
        return self.cols * self.resolution_m

    @property
    def height_m(self) -> float:
        """Extent along y in metres."""
        return self.rows * self.resolution_m

    def world_to_cell(self, x: float, y: float) -> Cell:
        """The cell containing map point ``(x, y)`` (may be off the grid: see ``in_bounds``)."""
        return (
            math.floor((y - self.origin_xy[1]) / self.resolution_m),
            math.floor((x - self.origin_xy[0]) / self.resolution_m),
        )

    def cell_to_world(self, r: int, c: int) -> tuple[float, float]:
        """Map coordinates of the centre of cell ``(r, c)``."""
        return (
            self.origin_xy[0] + (c + 0.5) * self.resolution_m,
            self.origin_xy[1] + (r + 0.5) * self.resolution_m,
        )

    def in_bounds(self, cell: Cell) -> bool:
        """True if the cell lies on the grid."""
        return 0 <= cell[0] < self.rows and 0 <= cell[1] < self.cols

    def destination(self, name: str) -> Destination:
        """The destination called ``name`` (case-insensitive); MapError listing the known ones."""
        for d in self.destinations:
            if d.name == name or d.name.lower() == name.lower():
                return d
        known = ", ".join(d.name for d in self.destinations) or "none"
        raise MapError(f"{self.path or 'map'}: no destination named {name!r} (known: {known})")

    def with_grid(self, grid: np.ndarray) -> NavMap:
        """A copy of this map with other obstacles (same frame, destinations and anchors)."""
        return NavMap(
            grid,
            self.resolution_m,
            self.origin_xy,
            list(self.destinations),
            list(self.anchors),
            self.path,
            self.name,
            self.doorway_xy,
        )
