"""Progress along the route, arrival, silent re-routing and the goal-distance callouts."""

from __future__ import annotations

import math

from uwbnav.frames import heading_vector
from uwbnav.guidance.actions import ReplanRequest
from uwbnav.guidance.rules.after_arrival import start_watch
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.pacing import arrival_lead_s
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import ARRIVAL_TONE
from uwbnav.records import Priority


def update_progress(c: GuideContext, pos: tuple[float, float]) -> None:
    """Progress along the route from a fix (never backwards); the next waypoint's index."""
    g, p, tr = c.geom, c.p, c.trip
    tr.s, tr.xtrack, tr.k = g.progress(pos, tr.s, p.locate_window_m + p.lookahead_m, p.pass_radius_m)


def track_progress(c: GuideContext, t: float, out: list[Out]) -> None:
    """Arrival, silent re-routing and the goal callout from the latest valid fix."""
    g, m, p, tr = c.geom, c.motion, c.p, c.trip
    pos = m.pos
    if pos is None:
        return
    update_progress(c, pos)
    if arrival_due(c, t):
        c.state = TripState.ARRIVED
        c.reset_steering()
        tr.pending_info = None
        # the arrival earcon at once (a walker stops on it, a reaction after it), then the words
        earcon = c.voice.say(t, "arrived", out, tone=ARRIVAL_TONE, destination=tr.dest)
        start_watch(c, c.voice.heard_at(earcon))
        c.voice.say(t, "arrived", out, priority=Priority.INFO, destination=tr.dest)
        return
    if g.distance_to_path(pos) > p.off_route_m:
        if tr.off_since is None:
            tr.off_since = t
        due = tr.replan_t is None or t - tr.replan_t >= p.replan_retry_s
        if t - tr.off_since >= p.off_route_confirm_s and due:
            # silently: the next prompt says what to do, from the new route
            out.append(ReplanRequest(t=t, x_m=pos[0], y_m=pos[1], reason="off_route"))
            tr.replan_t = t
    else:
        tr.off_since = None
        tr.replan_t = None
    remaining = g.remaining_m(pos, tr.k)
    if tr.prev_remaining is not None:
        for d in p.callout_distances_m:
            if (
                d > p.arrival_radius_m + p.callout_clear_m
                and d not in tr.callouts
                and tr.prev_remaining > d >= remaining
            ):
                tr.callouts.add(d)
                tr.pending_info = ("goal_distance", {"distance": d}, t)
    tr.prev_remaining = remaining


def arrival_due(c: GuideContext, t: float) -> bool:
    """On the final leg, the user stands inside the arrival radius, or will stop inside it.

    A walking user acts on "arrived" only once it is said plus a reaction delay later, so it
    is said when the point where they would stop (walking on at their pace meanwhile) is
    inside the radius -- and the walk there is clear.
    """
    g, m, p, tr = c.geom, c.motion, c.p, c.trip
    assert m.pos is not None
    if tr.k != g.last_index or m.pos_t != t:
        return False
    gx, gy = g.goal
    near = math.hypot(gx - m.pos[0], gy - m.pos[1]) <= p.arrival_radius_m
    if (m.walking or m.maybe_walking) and m.heading is not None and c.state != TripState.HALT:
        # walking, or perhaps (a walk not yet above the fixes' scatter: one in eight arrivals
        # in simulated trips, and taken for standing they walked on past the goal): where
        # they will stop counts, not where they are. The speed is noisy (a single reading of
        # 1.6 m/s for a 1 m/s walker called arrival 2.6 m short); their learnt pace bounds it
        v = min(m.speed_mps, p.arrival_speed_cap_mps)
        if c.reaction.speed_learnt:
            v = min(v, c.reaction.speed_mps)
        d = v * arrival_lead_s(c, t)
        need = c.probe.need_m(m.pos, p.body_radius_m)
        clear = c.probe.walk_clear(m.pos, m.heading, need, d)
        if clear:
            # a slow stop would still walk into nothing: time it for the stop they will most
            # likely make (a shorter walk, so clear too), or the many who react faster than
            # the slow case stop short (slow walkers in the office, "arrived" 2 m before the
            # goal, standing 1.4 m short)
            d = v * arrival_lead_s(c, t, typical=True)
        ux, uy = heading_vector(m.heading)
        stop_at = (m.pos[0] + ux * d, m.pos[1] + uy * d)
        near = clear and math.hypot(gx - stop_at[0], gy - stop_at[1]) <= p.arrival_radius_m
    tr.arrive_run = tr.arrive_run + 1 if near else 0
    return tr.arrive_run >= p.arrival_confirm_fixes
