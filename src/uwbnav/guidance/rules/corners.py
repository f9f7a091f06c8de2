"""Where the route really turns ahead, and whether its turn prompt is about to fall due."""

from __future__ import annotations

from uwbnav.guidance.deviation import SLIGHT_LEFT, TURN_LEFT
from uwbnav.guidance.rules.context import GuideContext
from uwbnav.guidance.rules.pacing import speed_now


def next_corner(c: GuideContext) -> int | None:
    """The next waypoint where the route really turns (a bend over ±:attr:`GuidanceParams.bend_span_m`)."""
    g, p, tr = c.geom, c.p, c.trip
    for k in range(tr.k, g.last_index):
        if k in tr.corners_done:
            continue
        if g.cum_m[k] - tr.s > p.corner_horizon_m:
            return None
        if abs(g.bend_at(k, p.bend_span_m)) > p.corner_deg:
            return k
    return None


def corner_soon(c: GuideContext, t: float) -> bool:
    """The next corner's turn prompt falls due within a correction's effect time."""
    m, g = c.motion, c.geom
    assert m.pos is not None
    k = next_corner(c)
    if k is None:
        return False
    lead = c.voice.length_s(SLIGHT_LEFT) + 2.0 * c.reaction.delay_s + c.p.effect_s
    return g.distance_to(m.pos, k) <= speed_now(c, t) * (lead + c.voice.length_s(TURN_LEFT))
