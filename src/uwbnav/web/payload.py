"""The map as the status page draws it: a small JSON-able dict built from plain values.

The page never sees a planner or map object, only this payload, so the daemon, ``uwbnav view``
and the tests all hand the server the same thing. The occupancy grid is sent as one run-length
encoded list of cell codes (a room is a few dozen runs, a floor a few thousand) instead of a
``rows x cols`` nested list, which for a 75 x 75 grid would be 30 times larger.

Payload, ``version`` 1::

    {"version": 1, "name": "lab", "rows": 75, "cols": 75, "resolution_m": 0.1,
     "origin_xy": [0.0, 0.0],
     "cells_rle": [0, 412, 2, 6, ...],   # (code, count) pairs, row-major from row 0 (the bottom)
     "anchors": [{"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4}, ...],
     "destinations": [{"name": "door", "x": 1.2, "y": 6.9}, ...],
     "heading_offset_deg": 0.0}

Cell codes: 0 free, 1 inside the inflation zone only, 2 obstacle (the cell frame of docs/formats.md).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import MapError

PAYLOAD_VERSION = 1
CELL_FREE = 0
CELL_INFLATED = 1
CELL_OBSTACLE = 2


def _field(obj: Any, names: tuple[str, ...]) -> Any:
    """Read the first of ``names`` from a dict or an object (anchors and destinations come as both)."""
    for n in names:
        if isinstance(obj, dict):
            if n in obj and obj[n] is not None:
                return obj[n]
        elif getattr(obj, n, None) is not None:
            return getattr(obj, n)
    return None


def _finite(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise MapError(f"status page map: {what} must be a number, got {value!r}")
    f = float(value)
    if not math.isfinite(f):
        raise MapError(f"status page map: {what} must be finite, got {value!r}")
    return f


def rle_encode(codes: np.ndarray) -> list[int]:
    """Run-length encode a 1-D integer array as a flat ``[code, count, code, count, ...]`` list."""
    flat = np.asarray(codes).ravel()
    if flat.size == 0:
        return []
    starts = np.concatenate(([0], np.flatnonzero(np.diff(flat)) + 1))
    counts = np.diff(np.concatenate((starts, [flat.size])))
    out = np.empty(2 * starts.size, dtype=np.int64)
    out[0::2] = flat[starts]
    out[1::2] = counts
    return out.tolist()


def rle_decode(rle: list[int], size: int) -> np.ndarray:
    """Inverse of :func:`rle_encode` (used by tests and tools; the page has its own decoder)."""
    if len(rle) % 2:
        raise MapError("status page map: cells_rle must hold (code, count) pairs")
    codes = np.asarray(rle[0::2], dtype=np.uint8)
    counts = np.asarray(rle[1::2], dtype=np.int64)
    if counts.sum() != size:
        raise MapError(f"status page map: cells_rle covers {int(counts.sum())} cells, expected {size}")
    return np.repeat(codes, counts)


def _anchors(anchors: Iterable[Any]) -> list[dict[str, Any]]:
    out = []
    for i, a in enumerate(anchors):
        aid = _field(a, ("id", "anchor"))
        if aid is None or isinstance(aid, bool):
            raise MapError(f"status page map: anchor #{i + 1} has no 'id'")
        x = _finite(_field(a, ("x", "x_m")), f"anchor {aid} x")
        y = _finite(_field(a, ("y", "y_m")), f"anchor {aid} y")
        z_raw = _field(a, ("z", "z_m"))
        z = _finite(z_raw, f"anchor {aid} z") if z_raw is not None else 0.0
        out.append({"id": str(aid), "x": x, "y": y, "z": z})
    return out


def _destinations(destinations: Iterable[Any]) -> list[dict[str, Any]]:
    out = []
    for i, d in enumerate(destinations):
        name = _field(d, ("name",))
        if not isinstance(name, str) or not name:
            raise MapError(f"status page map: destination #{i + 1} has no 'name'")
        x = _finite(_field(d, ("x", "x_m")), f"destination {name!r} x")
        y = _finite(_field(d, ("y", "y_m")), f"destination {name!r} y")
        out.append({"name": name, "x": x, "y": y})
    return out


def map_payload(
    grid: np.ndarray | None,
    inflated: np.ndarray | None,
    resolution_m: float,
    origin_xy: tuple[float, float],
    anchors: list[dict],
    destinations: list[dict],
    name: str = "",
    *,
    heading_offset_deg: float = 0.0,
) -> dict:
    """Build the page's map payload from plain values.

    :param grid: ``[row, col]`` array, nonzero = obstacle, row 0 = the bottom of the plan; ``None``
        for a page without a floor plan (anchors and the track only).
    :param inflated: same shape, nonzero = blocked for planning (obstacles plus the inflation zone),
        or ``None`` when unknown.
    :param resolution_m: cell size in metres.
    :param origin_xy: map-frame position of the grid's lower-left corner, metres.
    :param anchors: ``{"id", "x", "y", "z"}`` dicts (or objects with ``id``/``x_m``/...).
    :param destinations: ``{"name", "x", "y"}`` dicts (or objects with ``name``/``x_m``/``y_m``).
    :param heading_offset_deg: added to raw IMU yaw to draw the walker's heading in map bearings.
    :raises MapError: naming the value that cannot be drawn.
    """
    res = _finite(resolution_m, "resolution_m")
    if res <= 0:
        raise MapError(f"status page map: resolution_m must be > 0, got {resolution_m!r}")
    try:
        ox, oy = origin_xy[0], origin_xy[1]
    except (TypeError, IndexError, KeyError) as e:
        raise MapError(f"status page map: origin_xy must be (x, y), got {origin_xy!r}") from e
    payload: dict[str, Any] = {
        "version": PAYLOAD_VERSION,
        "name": str(name),
        "resolution_m": res,
        "origin_xy": [_finite(ox, "origin x"), _finite(oy, "origin y")],
        "rows": 0,
        "cols": 0,
        "cells_rle": [],
        "anchors": _anchors(anchors or []),
        "destinations": _destinations(destinations or []),
        "heading_offset_deg": _finite(heading_offset_deg, "heading_offset_deg"),
    }
    if grid is None:
        return payload
    occ = np.asarray(grid)
    if occ.ndim != 2:
        raise MapError(f"status page map: grid must be 2-D [row, col], got shape {occ.shape}")
    codes = np.where(occ != 0, CELL_OBSTACLE, CELL_FREE).astype(np.uint8)
    if inflated is not None:
        inf = np.asarray(inflated)
        if inf.shape != occ.shape:
            raise MapError(f"status page map: inflated grid shape {inf.shape} differs from grid {occ.shape}")
        codes[(inf != 0) & (occ == 0)] = CELL_INFLATED
    payload["rows"], payload["cols"] = int(occ.shape[0]), int(occ.shape[1])
    payload["cells_rle"] = rle_encode(codes)
    return payload


def navmap_payload(
    navmap: Any, inflated: np.ndarray | None = None, *, heading_offset_deg: float = 0.0
) -> dict:
    """:func:`map_payload` from anything shaped like ``uwbnav.planning.NavMap`` (duck-typed).

    Reads ``grid``, ``resolution_m``, ``origin_xy``, ``anchors``, ``destinations`` and, for the
    name, ``name`` or the stem of ``path``; imports nothing from planning.
    """
    name = getattr(navmap, "name", None)
    if not name:
        path = getattr(navmap, "path", None)
        name = Path(str(path)).stem if path else ""
    return map_payload(
        navmap.grid,
        inflated,
        navmap.resolution_m,
        tuple(navmap.origin_xy),
        list(getattr(navmap, "anchors", None) or []),
        list(getattr(navmap, "destinations", None) or []),
        name=str(name),
        heading_offset_deg=heading_offset_deg,
    )
