"""Anchor geometry for the solvers.

The anchor model and its file form (``anchors.json``, map sidecars) are :mod:`uwbnav.anchors`,
shared with the map loader and the simulator; the names are re-exported here for positioning code.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uwbnav.anchors import MIN_ANCHORS, Anchor, anchors_from_dicts, load_anchors, usable_anchors

__all__ = [
    "COPLANAR_TOL_M",
    "MIN_ANCHORS",
    "Anchor",
    "anchor_array",
    "anchors_from_dicts",
    "load_anchors",
    "usable_anchors",
]

#: Anchors whose heights differ by less than this are treated as one plane: eq. 7 then has no
#: usable z information (AᵀA is singular or nearly so in z) and the solvers go 2-D.
COPLANAR_TOL_M = 0.15


def anchor_array(anchors: Sequence[Anchor]) -> np.ndarray:
    """Anchor positions as an (N, 3) float array, in the given order."""
    return np.array([a.xyz for a in anchors], dtype=float)
