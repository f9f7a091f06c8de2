"""UWB positioning: anchors, the paper's eq. 7, a robust NLOS-rejecting fix, a range-by-range EKF,
per-anchor calibration and the :class:`Positioner` facade the daemon drives.

Pure computation: imports no driver, no config loader, no daemon. See docs/positioning.md.
"""

from uwbnav.positioning.anchors import Anchor, anchors_from_dicts, load_anchors
from uwbnav.positioning.calibration import Calibration, calibrate, calibrate_from_points, load_calibration
from uwbnav.positioning.eq7 import solve_eq7
from uwbnav.positioning.params import PositioningParams
from uwbnav.positioning.positioner import METHODS, Positioner
from uwbnav.positioning.robust import solve_robust
from uwbnav.positioning.solution import Solution

__all__ = [
    "METHODS",
    "Anchor",
    "Calibration",
    "Positioner",
    "PositioningParams",
    "Solution",
    "anchors_from_dicts",
    "calibrate",
    "calibrate_from_points",
    "load_anchors",
    "load_calibration",
    "solve_eq7",
    "solve_robust",
]
