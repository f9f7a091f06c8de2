"""The installer's one-off calibration, done in the simulated room as docs/pi-setup.md asks of a real one.

A real installation measures its anchors' constant range offsets once (``uwbnav calibrate``):
the tag is held at a surveyed point with every anchor in line of sight while the wearer turns
slowly through a full circle, and the per-anchor median of the range errors is saved. The
simulated world draws those offsets per room (``RadioParams.bias_m`` ± ``bias_spread_m``); this
module records the same survey with the room's own radio model (noise, NLOS, body shadowing and
dropouts included) and runs the product's :func:`uwbnav.positioning.calibrate` on it, so the
trips then run on a calibrated installation exactly as the product is meant to be installed.
What calibration cannot remove (noise, NLOS through furniture, the body) stays in every range.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uwbnav.positioning import Anchor, calibrate
from uwbnav.positioning.calibration import Calibration
from uwbnav.records import Range
from uwbnav.sim.radio import Radio, SimAnchor

#: The survey: this long standing at the point, turning one full circle, at the radio's rate.
SURVEY_S = 30.0


def survey_point(
    radio: Radio, candidates: Sequence[tuple[float, float]], tag_height_m: float
) -> tuple[float, float]:
    """The first candidate with every anchor in line of sight (else the first candidate)."""
    if not candidates:
        raise ValueError("no candidate survey point")
    for xy in candidates:
        if all(radio.los_blocked_m(xy, a, tag_height_m) == 0.0 for a in radio.anchors):
            return xy
    return candidates[0]


def survey_calibration(
    radio: Radio,
    at_xy: tuple[float, float],
    tag_height_m: float,
    rng: np.random.Generator,
    *,
    seconds: float = SURVEY_S,
) -> Calibration:
    """Record ranges at ``at_xy`` while turning through 360° and calibrate on them.

    A copy of ``radio`` with its own random stream (same per-anchor offsets, same room) takes
    the survey, so the trip's own ranges are unaffected by whether the room was calibrated.
    """
    survey = Radio(radio.anchors, radio.occupancy, radio.params, rng)
    survey.offsets_m = dict(radio.offsets_m)
    xyz = (at_xy[0], at_xy[1], tag_height_m)
    ranges: list[Range] = []
    period = 1.0 / radio.params.rate_hz
    n = max(1, int(seconds / period))
    anchors: Sequence[SimAnchor] = radio.anchors
    for i in range(n):
        t = i * period
        a = anchors[i % len(anchors)]
        bearing = 360.0 * i / n
        r = survey.sample(t, xyz, a, bearing)
        if r is not None and math.isfinite(r.range_m):
            ranges.append(r)
    solver = [Anchor(a.id, a.x_m, a.y_m, a.z_m) for a in anchors]
    return calibrate(solver, ranges, xyz)
