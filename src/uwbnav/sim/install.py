"""The installer's one-off calibration, done in the simulated room as docs/pi-setup.md asks of a real one.

A real installation measures its anchors' constant range offsets once (``uwbnav calibrate``):
the tag is held at a surveyed point with every anchor in line of sight while the wearer turns
slowly through a full circle, and the per-anchor median of the range errors is saved. The
simulated world draws those offsets per room (``RadioParams.bias_m`` ± ``bias_spread_m``); this
module records the same survey with the room's own radio model (noise, NLOS, body shadowing and
dropouts included) and runs the product's :func:`uwbnav.positioning.calibrate` on it, so the
trips then run on a calibrated installation exactly as the product is meant to be installed.
What calibration cannot remove (noise, NLOS through furniture, the body) stays in every range.

In a building no one point sees every anchor. The installer then does what docs/positioning.md
asks (each anchor from a point in line of sight, a few metres off): the survey adds points,
each chosen to see as many of the anchors not yet surveyed as possible, and all recordings go
into one multi-stop calibration (:func:`uwbnav.positioning.calibration.calibrate_stops`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.positioning.calibration import Calibration, _poses, calibrate_stops
from uwbnav.records import Range
from uwbnav.sim.radio import Radio

#: The survey: this long standing at the point, turning one full circle, at the radio's rate.
SURVEY_S = 30.0
#: Extra survey points (building case): distance to the anchors they are chosen for, metres.
EXTRA_POINT_M = (2.0, 10.0)
#: Candidate points for extra survey stops: a grid of this spacing over free space.
CANDIDATE_STEP_M = 1.0
#: A survey stop needs this much room around it (a person turning on the spot).
STOP_CLEARANCE_M = 0.5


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
    anchors: Sequence[Anchor] = radio.anchors
    stops = [(at_xy, list(anchors))]
    # The point sees every anchor in a room; in a building, add stops for the anchors it misses.
    stops[0] = (at_xy, [a for a in anchors if _sees(radio, at_xy, a, tag_height_m)] or list(anchors))
    missing = [a for a in anchors if a not in stops[0][1]]
    if missing:
        if len(stops[0][1]) == len(anchors):
            stops = []
        stops = [s for s in stops if all(_sees(radio, s[0], a, tag_height_m) for a in s[1])]
        stops += _extra_stops(radio, missing, tag_height_m)
    samples: list[tuple[Range, tuple[float, float, float]]] = []
    period = 1.0 / radio.params.rate_hz
    n = max(1, int(seconds / period))
    t0 = 0.0
    for xy, seen in stops:
        xyz = (xy[0], xy[1], tag_height_m)
        for i in range(n):
            a = seen[i % len(seen)]
            bearing = 360.0 * i / n
            r = survey.sample(t0 + i * period, xyz, a, bearing)
            if r is not None and math.isfinite(r.range_m):
                samples.append((r, xyz))
        t0 += seconds + 10.0
    # Anchors no stop sees in line of sight (a corner anchor behind the outer walls) stay
    # uncalibrated, as they would in a real installation: a range through a wall says nothing
    # about the antenna delay.
    surveyed = {a.id for _, seen in stops for a in seen}
    solver = [a for a in anchors if a.id in surveyed]
    # Each stop is a full turn: as many poses as heading sectors it covered (the installer's
    # helmet logs its headings), so each anchor's own offset is calibrated, not only the common one.
    turn = _poses([360.0 * i / n for i in range(n)])
    by_stop: dict[tuple[float, float, float], list[Range]] = {}
    for r, xyz in samples:
        if r.anchor in surveyed:
            by_stop.setdefault(xyz, []).append(r)
    cal = calibrate_stops(solver, [(rs, xyz, turn) for xyz, rs in by_stop.items()])
    return Calibration(cal.offsets_m, {"at": [list(xy) for xy, _ in stops], **cal.meta})


def _sees(radio: Radio, xy: tuple[float, float], a: Anchor, tag_height_m: float) -> bool:
    return radio.los_blocked_m(xy, a, tag_height_m) == 0.0 and radio.in_reach((xy[0], xy[1], tag_height_m), a)


def _extra_stops(
    radio: Radio, missing: list[Anchor], tag_height_m: float
) -> list[tuple[tuple[float, float], list[Anchor]]]:
    """Survey stops for anchors the first point does not see: greedy cover of line-of-sight points."""
    occ = radio.occupancy
    x0, x1, y0, y1 = occ.extent_m
    cands = [
        (float(x), float(y))
        for x in np.arange(x0 + 0.5, x1, CANDIDATE_STEP_M)
        for y in np.arange(y0 + 0.5, y1, CANDIDATE_STEP_M)
        if occ.clearance_m(float(x), float(y)) >= STOP_CLEARANCE_M
    ]
    lo, hi = EXTRA_POINT_M
    seen_from: dict[tuple[float, float], list[Anchor]] = {}
    for xy in cands:
        near = [a for a in missing if lo <= math.hypot(a.x_m - xy[0], a.y_m - xy[1]) <= hi]
        seen = [a for a in near if _sees(radio, xy, a, tag_height_m)]
        if seen:
            seen_from[xy] = seen
    stops: list[tuple[tuple[float, float], list[Anchor]]] = []
    left = {a.id for a in missing}
    while left and seen_from:
        xy, seen = max(seen_from.items(), key=lambda kv: sum(a.id in left for a in kv[1]))
        gain = [a for a in seen if a.id in left]
        if not gain:
            break
        stops.append((xy, seen))
        left -= {a.id for a in gain}
        del seen_from[xy]
    return stops
