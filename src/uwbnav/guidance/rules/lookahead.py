"""The clear walk ahead, how much of it the route explains, and when it is a danger.

"Stop." means danger: it is said when walking on along the heading runs into something before
a "Stop." said now would land -- unless the route itself turns away or ends first (a corner's
turn or arrival comes with prompts of its own, if there is still time to say them).
"""

from __future__ import annotations

from uwbnav.frames import deviation_deg
from uwbnav.guidance.deviation import TURN_LEFT
from uwbnav.guidance.rules.context import GuideContext
from uwbnav.guidance.rules.corners import next_corner
from uwbnav.guidance.rules.pacing import arrival_lead_s, pace_mps, setting_off, stop_dist_m
from uwbnav.guidance.rules.ways import pursuit
from uwbnav.guidance.trip_state import TripState


def heading_run_m(c: GuideContext, *, spread: bool = True) -> float:
    """The clear walk along the heading, the body and its danger buffer kept, up to the horizon.

    With ``spread``, checked ``lookahead_spread_deg`` either side of the heading too, where set
    (off by default): a walk without sight wobbles by a few degrees, and the one ray along the
    heading meets a corner beside the way only once the wobble swings onto it, too late for a
    stop.
    """
    m, p = c.motion, c.p
    assert m.pos is not None and m.heading is not None
    horizon = pace_mps(c) * p.danger_horizon_s
    need = c.probe.need_m(m.pos, p.body_radius_m + p.danger_buffer_m)
    return c.probe.run_m(m.pos, m.heading, need, horizon, p.lookahead_spread_deg if spread else 0.0)


def run_ahead(c: GuideContext, t: float, *, spread: bool = True) -> tuple[float, float]:
    """(clear run along the heading, how much of it the route explains) in metres.

    ``spread`` as in :func:`heading_run_m` (off for a wait that is not about safety).

    The second is where the route itself turns away or ends: a wall beyond the next corner
    (which gets its own turn prompt) or furniture beyond the goal (arrival stops the user)
    is expected, not a danger, while the user heads along the route.
    """
    m, p, g = c.motion, c.p, c.geom
    assert m.pos is not None and m.heading is not None
    run = heading_run_m(c, spread=spread)
    dev = deviation_deg(pursuit(c, m.pos, c.trip.s), m.heading)
    if abs(dev) > p.straight_deg + p.hysteresis_deg:
        return run, 0.0
    k = next_corner(c)
    if k is not None:
        # a wall beyond the corner: its turn comes first -- if there is still time to say it
        # (else the corner is a danger like any other, and the user is stopped before it)
        dk = g.distance_to(m.pos, k)
        v = max(m.speed_mps, pace_mps(c))
        turn_s = c.voice.length_s("turn_left_clock", command=TURN_LEFT, clock=9) + c.reaction.delay_s
        if dk >= v * turn_s * p.corner_late_share or c.state == TripState.TURN:
            return run, dk
        return run, 0.0
    if c.trip.k == g.last_index:
        # furniture beyond the goal: arrival stops the user first -- if it can still be said
        # in time for that (else it is a danger like any other)
        v = max(m.speed_mps, pace_mps(c))
        if run >= v * (arrival_lead_s(c, t) + p.halt_time_s):
            return run, g.distance_to(m.pos, g.last_index)
    return run, 0.0


def danger_ahead(c: GuideContext, t: float) -> bool:
    """Walking on along the heading runs into something before a "Stop." said now would land.

    Not when the route explains it (a corner or the goal comes first, with prompts of its
    own). While a walking turn is under way the heading sweeps, so only what is close
    counts: the time "Stop." needs with a slow stop (reaction and halting), without the margin.
    """
    m = c.motion
    moving = m.walking or setting_off(c, t) or m.may_walk_into_danger
    if not c.probe.known or not moving or m.pos is None or m.heading is None:
        return False
    run, explained = run_ahead(c, t)
    gap = t - m.pos_t if m.pos_t is not None else 0.0
    if gap > c.p.fix_gap_s:
        # no fix for a while: they walk on from the last one, and the route's own prompts
        # (a corner's turn, "arrived") cannot be timed without a position
        run -= max(m.speed_mps, pace_mps(c) if setting_off(c, t) else 0.0) * gap
        explained = 0.0
    if explained > 0 and run >= explained - c.p.expected_slack_m:
        return False  # the way bends or ends before the obstacle: the route's prompts handle it
    return run < stop_dist_m(c, margin=c.state != TripState.TURN)
