"""UWB anchors: the one model and the one parser of their file form.

``[{"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4}, ...]``: metres in the map frame, the same list in
``anchors.json`` (``{"anchors": [...]}``), in a map's sidecar and in a layout;
extra keys are allowed and ignored. The map loader, the positioner and the simulator's radio all
hold :class:`Anchor` objects. Every problem is an :class:`~uwbnav.errors.AnchorError` naming the
file (or ``source``) and the key, so an admin can fix the file without reading code.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import AnchorError

#: Fewer anchors cannot give a 2-D fix from ranges alone.
MIN_ANCHORS = 3

#: Anchors closer than this to a common line (in the floor plane) give no 2-D fix.
COLLINEAR_TOL_M = 0.2

#: A map-frame coordinate (anchor, destination, map origin) further than this from the origin is
#: a typo: a building is not a city. The map loader uses the same bound.
MAX_COORD_M = 100_000.0


@dataclass(frozen=True, slots=True)
class Anchor:
    """One UWB anchor at a fixed, surveyed point of the map frame (metres)."""

    id: str
    x_m: float
    y_m: float
    z_m: float

    @property
    def xyz(self) -> tuple[float, float, float]:
        """The position as an (x, y, z) tuple."""
        return (self.x_m, self.y_m, self.z_m)

    def to_dict(self) -> dict[str, Any]:
        """The file form ``{"id", "x", "y", "z"}``."""
        return {"id": self.id, "x": self.x_m, "y": self.y_m, "z": self.z_m}


def _coord(item: dict[str, Any], key: str, where: str) -> float:
    if key not in item:
        raise AnchorError(f"{where}: missing key {key!r}")
    v = item[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise AnchorError(f"{where}: key {key!r} must be a finite number of metres, got {v!r}")
    if abs(v) > MAX_COORD_M:
        raise AnchorError(f"{where}: key {key!r} = {v} is more than {MAX_COORD_M:g} m from the origin")
    return float(v)


def parse_anchors(items: Any, source: str | Path) -> list[Anchor]:
    """Anchors from their file form ``[{"id", "x", "y", "z"}, ...]``; ``source`` names the file in errors.

    Checks the shape, the ids (non-empty, unique) and the coordinates (finite numbers of metres).
    How many there are and how they stand is :func:`usable_anchors`' business: a map may carry
    none (``map.anchors`` names a file instead).
    """
    if not isinstance(items, list | tuple):
        raise AnchorError(f"{source}: 'anchors' must be a list of objects, got {type(items).__name__}")
    out: list[Anchor] = []
    seen: set[str] = set()
    for i, item in enumerate(items):
        where = f"{source}: anchors[{i}]"
        if not isinstance(item, dict):
            raise AnchorError(f"{where}: must be an object with id, x, y, z")
        aid = item.get("id")
        if isinstance(aid, bool) or not isinstance(aid, str | int) or str(aid).strip() == "":
            raise AnchorError(f"{where}: key 'id' must be a non-empty string, got {aid!r}")
        aid = str(aid).strip()
        if aid in seen:
            raise AnchorError(f"{where}: duplicate anchor id {aid!r}")
        seen.add(aid)
        out.append(Anchor(aid, _coord(item, "x", where), _coord(item, "y", where), _coord(item, "z", where)))
    return out


def usable_anchors(anchors: Iterable[Anchor], source: str | Path) -> list[Anchor]:
    """``anchors`` if they can give a fix: at least three, not all on one line in the floor plane."""
    out = list(anchors)
    if len(out) < MIN_ANCHORS:
        raise AnchorError(
            f"{source}: {len(out)} anchor(s) given, at least {MIN_ANCHORS} are needed for a fix"
        )
    if planar_spread_m(out) < COLLINEAR_TOL_M:
        raise AnchorError(
            f"{source}: the anchors lie on one line in the floor plane (spread "
            f"{planar_spread_m(out):.2f} m); move one off the line"
        )
    return out


def anchors_from_dicts(items: Any, source: str | Path) -> list[Anchor]:
    """:func:`parse_anchors`, then :func:`usable_anchors`: anchors a positioner can use."""
    return usable_anchors(parse_anchors(items, source), source)


def load_anchors(path: str | Path) -> list[Anchor]:
    """Read an ``anchors.json`` file; raises :class:`AnchorError` naming file and key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as e:
        raise AnchorError(f"{p}: no such anchors file") from e
    except IsADirectoryError as e:
        raise AnchorError(f"{p}: is a directory, expected anchors.json") from e
    except (OSError, UnicodeDecodeError) as e:
        raise AnchorError(f"{p}: cannot read ({e})") from e
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise AnchorError(f"{p}:{e.lineno}: not valid JSON ({e.msg})") from e
    if not isinstance(doc, dict) or "anchors" not in doc:
        raise AnchorError(f"{p}: expected an object with key 'anchors'")
    return anchors_from_dicts(doc["anchors"], str(p))


def planar_spread_m(anchors: Sequence[Anchor]) -> float:
    """The smaller principal spread (std dev) of the anchors in the floor plane: ~0 when collinear."""
    xy = np.array([(a.x_m, a.y_m) for a in anchors], dtype=float)
    if len(xy) < 2:
        return 0.0
    sv = np.linalg.svd(xy - xy.mean(axis=0), compute_uv=False)
    return float(sv[-1] / math.sqrt(len(xy))) if len(sv) > 1 else 0.0
