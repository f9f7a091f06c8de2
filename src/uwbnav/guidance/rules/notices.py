"""Information ("Going to the door, 6 metres.", goal distances) said only where it cannot hold
up a direction cue."""

from __future__ import annotations

from uwbnav.guidance.deviation import TURN_LEFT
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.corners import next_corner
from uwbnav.guidance.rules.lookahead import run_ahead
from uwbnav.guidance.rules.pacing import speed_now
from uwbnav.guidance.trip_state import TripState


def flush_info(c: GuideContext, t: float, out: list[Out]) -> None:
    """Say a pending notice only where it cannot hold up a direction cue.

    The speaker plays one phrase at a time: a notice playing when a corner's turn or a
    correction is due would delay it by its whole length (and "arrived", which cuts it). So a
    notice waits for a walk with no corner, no goal and nothing ahead for its airtime plus a
    prompt's; one not said within :attr:`GuidanceParams.info_max_wait_s` is dropped (it was
    news then, not now).
    """
    tr = c.trip
    if tr.pending_info is None:
        return
    key, fields, since = tr.pending_info
    if t - since > c.p.info_max_wait_s:
        tr.pending_info = None
        return
    m = c.motion
    if c.state != TripState.WALK or not m.walking or t < c.steer.quiet_until:
        return
    g = c.geom
    assert m.pos is not None
    busy_s = c.voice.length_s(key, **fields) + c.voice.length_s(TURN_LEFT) + c.reaction.delay_s
    reach = speed_now(c, t) * busy_s + c.p.corner_lead_m
    k = next_corner(c)
    if k is not None and g.distance_to(m.pos, k) < reach:
        return
    if c.trip.k == g.last_index and g.distance_to(m.pos, g.last_index) < reach + c.p.arrival_radius_m:
        return  # "arrived" is due within it (and cuts it: a notice then is no news)
    # a notice waits for a clear way along the heading; the safety look's spread either side
    # (lookahead_spread_deg) is for stopping someone, and held the notice in every lab trip
    run, explained = run_ahead(c, t, spread=False)
    if run < min(explained - c.p.expected_slack_m, reach):
        return
    tr.pending_info = None
    c.voice.say(t, key, out, **fields)
