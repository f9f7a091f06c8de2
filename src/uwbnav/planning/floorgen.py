"""A generated clinic/hospital floor: a grid of corridors, rooms off them with doors, furniture.

Used for the bundled ``maps/clinic`` (40 × 40 m) and the 100 × 100 m floor of ``uwbnav bench
planning``. Deterministic for a given seed.
"""

from __future__ import annotations

import random

from uwbnav.anchors import Anchor
from uwbnav.planning.layout import Furniture, Layout, Rect
from uwbnav.planning.navmap import Destination

CORRIDOR_M = 2.4  # hospital corridors are 2.4 m wide so two beds can pass
WALL_M = 0.2
DOOR_M = 1.2  # patient-room doors take a bed

_PLACES = [
    ("reception", "the reception desk", "quầy lễ tân"),
    ("pharmacy", "the pharmacy", "nhà thuốc"),
    ("radiology", "radiology", "khoa chẩn đoán hình ảnh"),
    ("laboratory", "the laboratory", "phòng xét nghiệm"),
    ("cafeteria", "the cafeteria", "căng tin"),
    ("restroom", "the restroom", "nhà vệ sinh"),
    ("ward_a", "ward A", "khu điều trị A"),
    ("ward_b", "ward B", "khu điều trị B"),
]


def generate_floor(
    width_m: float = 40.0,
    height_m: float = 40.0,
    *,
    seed: int = 0,
    resolution_m: float = 0.1,
    block_m: float = 12.0,
) -> Layout:
    """A floor of ``width_m × height_m``: corridors every ``block_m``, rooms between them."""
    rng = random.Random(seed)
    walls: list[Rect] = []
    doors: list[Rect] = []
    furniture: list[Furniture] = []
    room_centres: list[tuple[float, float]] = []
    # Corridor centre lines (both directions), inside the outer wall.
    xs = _lines(width_m, block_m)
    ys = _lines(height_m, block_m)
    half = CORRIDOR_M / 2
    # Blocks between corridors are split into two rows of rooms, each opening onto a corridor.
    for x_lo, x_hi in zip(
        [0.1, *[x + half for x in xs]], [*[x - half for x in xs], width_m - 0.1], strict=True
    ):
        for y_lo, y_hi in zip(
            [0.1, *[y + half for y in ys]], [*[y - half for y in ys], height_m - 0.1], strict=True
        ):
            if x_hi - x_lo < 3.0 or y_hi - y_lo < 3.0:
                continue
            _block(rng, x_lo, y_lo, x_hi, y_hi, y_lo > 0.1, y_hi < height_m - 0.1, walls, doors, furniture,
                   room_centres)  # fmt: skip
    # Benches along the corridors, against one wall, with gaps (fixed furniture).
    for y in ys:
        for x in range(3, int(width_m) - 3, 9):
            bench = (float(x), y + half - 0.5, x + 1.6, y + half - 0.05)
            if any(_near(bench, d, 1.0) for d in doors):
                continue  # never in front of a door
            furniture.append(Furniture(f"bench_{len(furniture)}", *bench, False, "bench"))
    # Trolleys parked against the corridor walls (movable: they are what moves most in a ward).
    for x in xs:
        for y in range(5, int(height_m) - 5, 14):
            cart = (x - half + 0.05, float(y), x - half + 0.65, y + 1.0)
            crossing = any(abs(y + 0.5 - yc) < half + 1.0 for yc in ys)
            if not crossing and not any(_near(cart, d, 1.0) for d in doors):
                furniture.append(Furniture(f"trolley_{len(furniture)}", *cart, True, "trolley"))
    # Main entrance in the south wall, on the first vertical corridor.
    ex = xs[0] if xs else width_m / 2
    doors.append((ex - 1.0, 0.0, ex + 1.0, 0.2))
    doorway = (ex, 1.0)
    dests = [Destination("entrance", ex, 1.0, {"en": "the main entrance", "vi": "lối vào chính"})]
    # Named places: corridor crossings first (always reachable), then room centres.
    spots = [(x, y) for x in xs for y in ys] + room_centres
    rng.shuffle(spots)
    for (name, en, vi), (x, y) in zip(_PLACES, spots, strict=False):
        dests.append(Destination(name, round(x, 2), round(y, 2), {"en": en, "vi": vi}))
    anchors = []
    step = 12.0
    n = 0
    for ay in _grid_points(height_m, step):
        for ax in _grid_points(width_m, step):
            n += 1
            anchors.append(Anchor(f"A{n}", ax, ay, 2.8))
    return Layout(
        name=f"floor_{int(width_m)}x{int(height_m)}",
        width_m=width_m, height_m=height_m, resolution_m=resolution_m, outer_wall_m=0.2,
        walls=tuple(walls), doors=tuple(doors), furniture=tuple(furniture),
        destinations=tuple(dests), anchors=tuple(anchors), doorway_xy=doorway,
    )  # fmt: skip


def _near(a: Rect, b: Rect, margin: float) -> bool:
    return a[0] < b[2] + margin and b[0] - margin < a[2] and a[1] < b[3] + margin and b[1] - margin < a[3]


def _lines(extent: float, block: float) -> list[float]:
    n = max(1, round(extent / block) - 1)
    gap = extent / (n + 1)
    return [round(gap * (i + 1), 1) for i in range(n)]


def _grid_points(extent: float, step: float) -> list[float]:
    n = max(1, round(extent / step))
    return [round(extent * i / n, 2) for i in range(n + 1)]


def _block(
    rng: random.Random,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    door_south: bool,
    door_north: bool,
    walls: list[Rect],
    doors: list[Rect],
    furniture: list[Furniture],
    centres: list[tuple[float, float]],
) -> None:
    # Walls along the corridor sides of the block.
    walls.append((x0, y0, x1, y0 + WALL_M))
    walls.append((x0, y1 - WALL_M, x1, y1))
    walls.append((x0, y0, x0 + WALL_M, y1))
    walls.append((x1 - WALL_M, y0, x1, y1))
    if door_south and door_north:
        # Two rows of rooms back to back, each opening onto its own corridor.
        ym = round((y0 + y1) / 2, 1)
        walls.append((x0, ym - WALL_M / 2, x1, ym + WALL_M / 2))
        rows = [(y0, ym, y0), (ym, y1, y1 - WALL_M)]
    else:
        # A block on the edge of the floor: one row of deep rooms opening onto the inner corridor.
        rows = [(y0, y1, y0 if door_south else y1 - WALL_M)]
    for row_lo, row_hi, door_y in rows:
        x = x0
        while x1 - x > 3.0:
            w = rng.uniform(3.5, 6.0)
            xe = x1 if x1 - (x + w) < 3.0 else round(x + w, 1)
            if xe < x1:
                walls.append((xe - WALL_M / 2, row_lo, xe + WALL_M / 2, row_hi))
            dx = round(rng.uniform(x + 0.6, max(x + 0.6, xe - DOOR_M - 0.6)), 1)
            doors.append((dx, door_y - 0.01, dx + DOOR_M, door_y + WALL_M + 0.01))
            cx, cy = (x + xe) / 2, (row_lo + row_hi) / 2
            centres.append((round(cx, 1), round(cy, 1)))
            _furnish(rng, x + WALL_M, row_lo + WALL_M, xe - WALL_M, row_hi - WALL_M, door_y, dx, furniture)
            x = xe


def _furnish(
    rng: random.Random, x0: float, y0: float, x1: float, y1: float, door_y: float, door_x: float,
    furniture: list[Furniture],
) -> None:  # fmt: skip
    # A bed or table against the wall opposite the door, a cabinet in a corner, a chair.
    far_top = door_y < (y0 + y1) / 2
    w = min(2.0, x1 - x0 - 1.5)
    if w > 0.8:
        bx = round(rng.uniform(x0 + 0.1, x1 - w - 0.1), 1)
        by = round(y1 - 1.0, 1) if far_top else round(y0 + 0.1, 1)
        furniture.append(Furniture(f"bed_{len(furniture)}", bx, by, bx + w, by + 0.9, True, "bed"))
    cab_x = x0 + 0.1 if door_x > (x0 + x1) / 2 else x1 - 0.7
    cab_y = y0 + 0.1 if far_top else y1 - 0.7
    furniture.append(Furniture(f"cabinet_{len(furniture)}", round(cab_x, 1), round(cab_y, 1),
                               round(cab_x + 0.6, 1), round(cab_y + 0.6, 1), False, "cabinet"))  # fmt: skip
