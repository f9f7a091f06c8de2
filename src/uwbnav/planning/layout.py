"""Declarative floor layouts: a room (or floor) of walls, doors and named furniture rectangles.

A layout file (``maps/lab/layout.yaml``, format in maps/README.md) is the source of truth for the
bundled maps: :meth:`Layout.save` renders it to the ROS YAML + PGM + sidecar that ``load_map``
reads, and :meth:`Layout.rearranged` moves the movable furniture for the "rearranged" scenario of
the paper's trials while keeping every destination and the doorway reachable.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from uwbnav.anchors import Anchor
from uwbnav.errors import MapError
from uwbnav.planning.inflation import inflate
from uwbnav.planning.mapfile import (
    _number,
    _read_yaml,
    check_geometry,
    parse_anchors,
    parse_destinations,
    save_map,
)
from uwbnav.planning.navmap import Destination, NavMap
from uwbnav.planning.params import PlanningParams

Rect = tuple[float, float, float, float]

#: Furniture keeps at least this far from destinations and the doorway when it is moved, so a
#: 0.25 m-radius walker can stand at every destination (the body radius plus a hand's width).
KEEP_CLEAR_M = 0.5


@dataclass(frozen=True, slots=True)
class Furniture:
    """An axis-aligned piece of furniture, ``[x0, x1] × [y0, y1]`` metres in the map frame."""

    name: str
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    movable: bool = False
    kind: str = ""

    @property
    def rect(self) -> Rect:
        """``(x0, y0, x1, y1)``."""
        return (self.x0_m, self.y0_m, self.x1_m, self.y1_m)


@dataclass(frozen=True)
class Layout:
    """A rectangular floor: outer walls, interior walls, door openings, furniture and places."""

    name: str
    width_m: float
    height_m: float
    resolution_m: float = 0.1
    origin_xy: tuple[float, float] = (0.0, 0.0)
    outer_wall_m: float = 0.1
    walls: tuple[Rect, ...] = ()
    doors: tuple[Rect, ...] = ()
    furniture: tuple[Furniture, ...] = ()
    destinations: tuple[Destination, ...] = ()
    anchors: tuple[Anchor, ...] = ()
    doorway_xy: tuple[float, float] | None = None
    source: Path | None = field(default=None, compare=False)

    # -- files ----------------------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | Path) -> Layout:
        """Read a layout YAML file (MapError naming the file and field on any problem)."""
        p = Path(path)
        if not p.is_file():
            raise MapError(f"{p}: layout file not found")
        return cls.from_dict(_read_yaml(p), source=p)

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str | Path = "layout") -> Layout:
        """Build a layout from its YAML mapping."""
        src = Path(source)
        size = doc.get("size_m")
        if not (isinstance(size, list) and len(size) == 2 and all(_is_num(v) and v > 0 for v in size)):
            raise MapError(f"{src}: field 'size_m' must be [width, height] in metres, got {size!r}")
        res = _number(doc, "resolution_m", src, default=0.1)
        if res <= 0:
            raise MapError(f"{src}: field 'resolution_m' must be > 0, got {res}")
        origin = doc.get("origin", [0.0, 0.0])
        if not (isinstance(origin, list) and len(origin) == 2 and all(_is_num(v) for v in origin)):
            raise MapError(f"{src}: field 'origin' must be [x, y] in metres, got {origin!r}")
        # Before rendering: a wrong resolution must not allocate a gigantic grid first.
        check_geometry(
            src,
            float(res),
            (float(origin[0]), float(origin[1])),
            (math.ceil(float(size[1]) / res), math.ceil(float(size[0]) / res)),
        )
        furniture = []
        items = doc.get("furniture", [])
        if not isinstance(items, list):
            raise MapError(f"{src}: field 'furniture' must be a list")
        names: set[str] = set()
        for i, item in enumerate(items):
            if not isinstance(item, dict) or not isinstance(item.get("name"), str):
                raise MapError(f"{src}: furniture[{i}] must be a mapping with name, rect, movable")
            if item["name"] in names:
                raise MapError(f"{src}: furniture[{i}]: name {item['name']!r} is used twice")
            names.add(item["name"])
            x0, y0, x1, y1 = _rect(item.get("rect"), f"{src}: furniture[{i}].rect")
            movable = item.get("movable", False)
            if not isinstance(movable, bool):
                raise MapError(f"{src}: furniture[{i}].movable must be true or false, got {movable!r}")
            furniture.append(Furniture(item["name"], x0, y0, x1, y1, movable, str(item.get("kind", ""))))
        door = doc.get("doorway")
        doorway = None
        if door is not None:
            if not isinstance(door, dict):
                raise MapError(f"{src}: field 'doorway' must be a mapping with x and y")
            doorway = (_number(door, "x", f"{src}: doorway"), _number(door, "y", f"{src}: doorway"))
        layout = cls(
            name=str(doc.get("name", src.parent.name if src.name == "layout.yaml" else src.stem)),
            width_m=float(size[0]),
            height_m=float(size[1]),
            resolution_m=res,
            origin_xy=(float(origin[0]), float(origin[1])),
            outer_wall_m=_number(doc, "outer_wall_m", src, default=0.1),
            walls=tuple(_rects(doc.get("walls", []), f"{src}: walls")),
            doors=tuple(_rects(doc.get("doors", []), f"{src}: doors")),
            furniture=tuple(furniture),
            destinations=(),
            anchors=tuple(parse_anchors(doc.get("anchors", []), src)),
            doorway_xy=doorway,
            source=src,
        )
        shell = NavMap(np.zeros(layout.shape, dtype=bool), res, layout.origin_xy, path=src)
        dests = parse_destinations(doc.get("destinations", []), src, shell)
        return replace(layout, destinations=tuple(dests))

    def save(self, directory: str | Path, name: str | None = None) -> Path:
        """Render and write ``name.yaml`` + ``name.pgm`` + ``name.nav.yaml``; returns the YAML path."""
        return save_map(self.to_navmap(), directory, name or self.name)

    # -- rendering ------------------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int]:
        """Grid ``(rows, cols)``."""
        return (round(self.height_m / self.resolution_m), round(self.width_m / self.resolution_m))

    def _cells(self, rect: Rect) -> tuple[slice, slice]:
        x0, y0, x1, y1 = rect
        ox, oy = self.origin_xy
        res = self.resolution_m
        rows, cols = self.shape
        # A cell belongs to a rectangle when it overlaps it by more than a rounding error.
        r0 = max(0, math.floor((y0 - oy) / res + 1e-6))
        r1 = min(rows, math.ceil((y1 - oy) / res - 1e-6))
        c0 = max(0, math.floor((x0 - ox) / res + 1e-6))
        c1 = min(cols, math.ceil((x1 - ox) / res - 1e-6))
        return slice(r0, max(r0, r1)), slice(c0, max(c0, c1))

    def render_structure(self) -> np.ndarray:
        """Walls only (outer ring, interior walls, minus door openings)."""
        grid = np.zeros(self.shape, dtype=bool)
        t = self.outer_wall_m
        if t > 0:
            ox, oy = self.origin_xy
            w, h = self.width_m, self.height_m
            for r in ((ox, oy, ox + w, oy + t), (ox, oy + h - t, ox + w, oy + h),
                      (ox, oy, ox + t, oy + h), (ox + w - t, oy, ox + w, oy + h)):  # fmt: skip
                grid[self._cells(r)] = True
        for r in self.walls:
            grid[self._cells(r)] = True
        for r in self.doors:
            grid[self._cells(r)] = False
        return grid

    def render(self) -> np.ndarray:
        """The obstacle grid ``[row, col]`` (row 0 = bottom): walls and all furniture."""
        grid = self.render_structure()
        for f in self.furniture:
            grid[self._cells(f.rect)] = True
        return grid

    def to_navmap(self, path: Path | None = None) -> NavMap:
        """The rendered map with this layout's destinations, anchors and doorway."""
        return NavMap(
            self.render(), self.resolution_m, self.origin_xy, list(self.destinations),
            list(self.anchors), path if path is not None else self.source, self.name,
            self.doorway_xy,
        )  # fmt: skip

    # -- checks and rearrangement -----------------------------------------------------------------

    def places(self) -> list[tuple[str, float, float]]:
        """Every point that must stay reachable: the destinations and the doorway."""
        out = [(d.name, d.x_m, d.y_m) for d in self.destinations]
        if self.doorway_xy is not None:
            out.append(("doorway", *self.doorway_xy))
        return out

    def unreachable(self, params: PlanningParams | None = None) -> list[str]:
        """Names of places the router cannot stand a walker at or reach from the others.

        The router's own lethal radius, ``params.lethal_radius_m``.
        """
        params = params or PlanningParams()
        free = ~inflate(self.render(), self.resolution_m, params.lethal_radius_m)
        # 4-connectivity equals 8-connectivity without corner cutting (a diagonal needs both sides free).
        labels, _ = ndimage.label(free)
        nav = NavMap(free, self.resolution_m, self.origin_xy)
        found: list[tuple[str, int]] = []
        bad: list[str] = []
        for name, x, y in self.places():
            r, c = nav.world_to_cell(x, y)
            lab = int(labels[r, c]) if nav.in_bounds((r, c)) else 0
            (bad.append(name) if lab == 0 else found.append((name, lab)))
        if found:
            # The component holding most places is "the floor"; the others are cut off from it.
            counts: dict[int, int] = {}
            for _, lab in found:
                counts[lab] = counts.get(lab, 0) + 1
            main = max(counts, key=lambda k: counts[k])
            bad += [n for n, lab in found if lab != main]
        return bad

    def rearranged(
        self,
        rng: random.Random,
        *,
        params: PlanningParams | None = None,
        keep_clear_m: float = KEEP_CLEAR_M,
        max_shift_m: float | None = None,
        attempts: int = 200,
    ) -> Layout:
        """A copy with every movable piece moved to a random free spot (maybe turned 90°).

        Pieces never overlap walls or other furniture, stay ``keep_clear_m`` from every
        destination, the doorway and the door openings, and the result keeps every place
        reachable for the walker. ``max_shift_m`` limits how far a piece's centre moves.
        Raises MapError if no such arrangement is found in ``attempts`` tries.
        """
        params = params or PlanningParams()
        movable = [f for f in self.furniture if f.movable]
        if not movable:
            return self
        fixed = [f for f in self.furniture if not f.movable]
        places = self.places()
        door_zones = [(x0 - keep_clear_m, y0 - keep_clear_m, x1 + keep_clear_m, y1 + keep_clear_m)
                      for x0, y0, x1, y1 in self.doors]  # fmt: skip
        for _ in range(attempts):
            occupied = self.render_structure()
            for f in fixed:
                occupied[self._cells(f.rect)] = True
            moved: dict[str, Furniture] = {}
            order = list(movable)
            rng.shuffle(order)
            for f in order:
                spot = self._place(f, occupied, rng, places, door_zones, keep_clear_m, max_shift_m)
                if spot is None:
                    break
                moved[f.name] = spot
                occupied[self._cells(spot.rect)] = True
            else:
                cand = replace(self, furniture=tuple(moved.get(f.name, f) for f in self.furniture))
                if not cand.unreachable(params):
                    return cand
        raise MapError(
            f"{self.source or self.name}: could not rearrange the movable furniture in {attempts} tries "
            "while keeping every destination reachable"
        )

    def _place(
        self,
        f: Furniture,
        occupied: np.ndarray,
        rng: random.Random,
        places: list[tuple[str, float, float]],
        door_zones: list[Rect],
        keep_clear_m: float,
        max_shift_m: float | None,
    ) -> Furniture | None:
        w, h = f.x1_m - f.x0_m, f.y1_m - f.y0_m
        cx, cy = (f.x0_m + f.x1_m) / 2, (f.y0_m + f.y1_m) / 2
        ox, oy = self.origin_xy
        t = self.outer_wall_m
        res = self.resolution_m
        for _ in range(100):
            ww, hh = (h, w) if rng.random() < 0.5 else (w, h)
            lo_x, hi_x = ox + t, ox + self.width_m - t - ww
            lo_y, hi_y = oy + t, oy + self.height_m - t - hh
            if max_shift_m is not None:
                lo_x, hi_x = max(lo_x, cx - max_shift_m - ww / 2), min(hi_x, cx + max_shift_m - ww / 2)
                lo_y, hi_y = max(lo_y, cy - max_shift_m - hh / 2), min(hi_y, cy + max_shift_m - hh / 2)
            if hi_x < lo_x or hi_y < lo_y:
                continue
            # Snap to the grid so the rendered piece keeps its size exactly.
            x0 = ox + round((rng.uniform(lo_x, hi_x) - ox) / res) * res
            y0 = oy + round((rng.uniform(lo_y, hi_y) - oy) / res) * res
            rect = (round(x0, 6), round(y0, 6), round(x0 + ww, 6), round(y0 + hh, 6))
            if occupied[self._cells(rect)].any():
                continue
            if any(_rect_point_dist(rect, x, y) < keep_clear_m for _, x, y in places):
                continue
            if any(_overlap(rect, z) for z in door_zones):
                continue
            return replace(f, x0_m=rect[0], y0_m=rect[1], x1_m=rect[2], y1_m=rect[3])
        return None


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _rect(v: Any, where: str) -> Rect:
    if not (isinstance(v, list | tuple) and len(v) == 4 and all(_is_num(x) for x in v)):
        raise MapError(f"{where}: must be [x0, y0, x1, y1] in metres, got {v!r}")
    x0, y0, x1, y1 = (float(x) for x in v)
    if x1 <= x0 or y1 <= y0:
        raise MapError(f"{where}: needs x0 < x1 and y0 < y1, got {list(v)}")
    return (x0, y0, x1, y1)


def _rects(v: Any, where: str) -> list[Rect]:
    if not isinstance(v, list):
        raise MapError(f"{where}: must be a list of [x0, y0, x1, y1]")
    return [_rect(r, f"{where}[{i}]") for i, r in enumerate(v)]


def _rect_point_dist(rect: Rect, x: float, y: float) -> float:
    x0, y0, x1, y1 = rect
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return math.hypot(dx, dy)


def _overlap(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
