"""Anchor coordinates: the ``anchors.json`` file (docs/formats.md) and the same dict form in map sidecars.

``{"anchors": [{"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4}, ...]}``: metres in the map frame; extra
keys are allowed and ignored. Every problem is an :class:`~uwbnav.errors.AnchorError` naming the
file (or ``source``) and the key, so an admin can fix the file without reading code.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import AnchorError

#: Fewer anchors cannot give a 2-D fix from ranges alone.
MIN_ANCHORS = 3

#: Anchors whose heights differ by less than this are treated as one plane: eq. 7 then has no
#: usable z information (AᵀA is singular or nearly so in z) and the solvers go 2-D.
COPLANAR_TOL_M = 0.15

#: Anchors closer than this to a common line (in the floor plane) give no 2-D fix.
COLLINEAR_TOL_M = 0.2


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


def _coord(item: dict[str, Any], key: str, where: str) -> float:
    if key not in item:
        raise AnchorError(f"{where}: missing key {key!r}")
    v = item[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise AnchorError(f"{where}: key {key!r} must be a finite number of metres, got {v!r}")
    return float(v)


def anchors_from_dicts(items: Sequence[dict[str, Any]], source: str) -> list[Anchor]:
    """Build anchors from ``[{"id", "x", "y", "z"}, ...]``; ``source`` names the file in errors.

    Checks ids (non-empty, unique), coordinates (finite numbers), the count (at least three) and
    that the anchors are not all on one line in the floor plane.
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


def load_anchors(path: str | Path) -> list[Anchor]:
    """Read an ``anchors.json`` file (docs/formats.md); raises :class:`AnchorError` naming file and key."""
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


def anchor_array(anchors: Sequence[Anchor]) -> np.ndarray:
    """Anchor positions as an (N, 3) float array, in the given order."""
    return np.array([a.xyz for a in anchors], dtype=float)


def height_spread_m(anchors: Sequence[Anchor]) -> float:
    """Peak-to-peak spread of the anchor heights."""
    z = [a.z_m for a in anchors]
    return max(z) - min(z)


def is_coplanar(anchors: Sequence[Anchor], tol_m: float = COPLANAR_TOL_M) -> bool:
    """True when the anchors give no usable height information (one plane, or only three)."""
    return len(anchors) < 4 or height_spread_m(anchors) < tol_m


def planar_spread_m(anchors: Sequence[Anchor]) -> float:
    """The smaller principal spread (std dev) of the anchors in the floor plane: ~0 when collinear."""
    xy = np.array([(a.x_m, a.y_m) for a in anchors], dtype=float)
    if len(xy) < 2:
        return 0.0
    sv = np.linalg.svd(xy - xy.mean(axis=0), compute_uv=False)
    return float(sv[-1] / math.sqrt(len(xy))) if len(sv) > 1 else 0.0
