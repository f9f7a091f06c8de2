"""Shared anchors and range helpers for the positioning tests (imported, not a conftest)."""

from __future__ import annotations

import math

from uwbnav.positioning import Anchor
from uwbnav.records import Range

SQUARE = [
    Anchor("A1", 0.0, 0.0, 2.4),
    Anchor("A2", 7.5, 0.0, 2.4),
    Anchor("A3", 7.5, 7.5, 2.4),
    Anchor("A4", 0.0, 7.5, 2.4),
]
SPREAD_3D = [
    Anchor("A1", 0.0, 0.0, 0.3),
    Anchor("A2", 7.5, 0.0, 2.6),
    Anchor("A3", 7.5, 7.5, 0.5),
    Anchor("A4", 0.0, 7.5, 2.5),
    Anchor("A5", 3.7, 3.9, 2.9),
]


def true_range(a: Anchor, x: float, y: float, z: float) -> float:
    return math.dist(a.xyz, (x, y, z))


def epoch(anchors, t, x, y, z, *, extra=None) -> list[Range]:
    """One exact range per anchor at time t (``extra`` adds metres per anchor id)."""
    extra = extra or {}
    return [Range(t=t, anchor=a.id, range_m=true_range(a, x, y, z) + extra.get(a.id, 0.0)) for a in anchors]
