"""ORIENT: a standing user is sent off along a clear way, or told how to face one.

In order of preference: "Go straight." when they face a clear way (or near enough the route's
way that walking corrections take the rest); a "slight" turn where every way it may be read as
is clear; a turn on the spot ended by the chime, aimed at a way at least as far round as a
chime can stop it; and when the way is nearer than that, first a turn away from it.
"""

from __future__ import annotations

from collections.abc import Callable

from uwbnav.frames import deviation_deg, wrap360
from uwbnav.guidance.clearance_probe import SEARCH_STEP_DEG
from uwbnav.guidance.deviation import ROTATE_LEFT, ROTATE_RIGHT, SLIGHT_LEFT, SLIGHT_RIGHT
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.pacing import MOST_RELAXED, least_rotation_deg, relax_level, walk_off_m
from uwbnav.guidance.rules.prompts import nudge, send_off, turn_prompt
from uwbnav.guidance.rules.ways import fan_clear, far_way, go_need_m, safe_bearing, walk_needed_m
from uwbnav.guidance.trip_state import TripState


def step(c: GuideContext, t: float, out: list[Out]) -> None:
    """A prompt for a standing user, if one is due (see the module docstring)."""
    m, p, st = c.motion, c.p, c.steer
    if t < st.quiet_until or c.trip.replan_t is not None:
        return
    assert m.heading is not None
    if m.walking and m.speed_mps > p.self_start_mps:
        c.state = TripState.WALK  # they set off by themselves: guide the walk
        return
    pos = m.stand_xy or m.pos
    assert pos is not None
    if unsettled_near_something(c, t, pos):
        return
    h = m.heading
    need = go_need_m(c, pos)
    walk = walk_off_m(c)

    # after a try that found no way, the heading's own spread is trusted (it is measured)
    spread = p.go_spread_deg if st.orient_tries < 1 else 0.0

    def walk_for(b: float) -> float:
        return walk_needed_m(c, pos, b, walk)

    def clear(b: float) -> bool:
        return c.probe.walk_clear(pos, b, need, walk_for, spread)

    route_way = safe_bearing(c, pos, far_way(c, pos))

    def centred(max_off_deg: float) -> float | None:
        return c.probe.centred_way(
            pos,
            route_way,
            need,
            walk_for,
            spread_deg=spread,
            max_off_deg=max_off_deg,
            margin_deg=p.turn_error_deg,
        )

    way = centred(p.search_deg)
    if way is None:
        # nothing within the search is clear at this level of relaxation, so turning cannot
        # find a way that the next tries would not also miss: relax now instead of after them
        level = relax_level(c)
        if level < MOST_RELAXED:
            st.orient_tries = (level + 1) * p.relax_every
            step(c, t, out)
            return
        # nothing toward the route is clear even for the shortest walk off (a spot boxed in
        # beside a chair): turning toward it again finds nothing, and people were turned to
        # and fro there until the trip timed out. The way out is then wherever there is room,
        # back if need be; the route's way is looked for again from where that walk ends (and
        # a walk off the route beyond off_route_m has it planned afresh).
        way = centred(180.0)
        if way is None:
            way = route_way
    dev = deviation_deg(way, h)
    sign = 1 if dev > 0 else -1
    # 1. facing the way, or near enough that walking corrections take the rest: off they go
    if clear(h) and (abs(dev) <= p.go_deg or abs(deviation_deg(route_way, h)) <= p.walk_on_deg):
        st.orient_tries = 0
        send_off(c, t, out, spoken=True)
        return
    st.orient_tries += 1
    # 2. a small turn, read as anything from a nudge to a third of a right angle, then off:
    #    only where every way it may end up is clear
    read = (
        (p.slight_read_min_deg, p.slight_read_max_deg)
        if st.orient_tries < 2
        else (p.slight_typical_min_deg, p.slight_typical_max_deg)
    )
    if abs(dev) <= p.standing_slight_deg and fan_clear(c, pos, h, sign, need, walk_for, read):
        nudge(c, t, out, SLIGHT_RIGHT if sign > 0 else SLIGHT_LEFT)
        return
    # 3. a turn on the spot ended by the chime. It cannot be ended sooner than the person's
    #    reaction at their turning rate, so it aims at a way at least that far round
    least = least_rotation_deg(c)
    target = way if abs(dev) >= least else reachable_way(c, h, route_way, least, clear)
    if target is not None:
        tdev = deviation_deg(target, h)
        turn_prompt(c, t, out, ROTATE_RIGHT if tdev > 0 else ROTATE_LEFT, target, tdev, walking=False)
        return
    # the way is nearer than a chime can stop a turn, and no other clear way is: first a turn
    # away from it, far enough that the turn back to it is one the chime can end on the way
    # (turning straight for it would land as far past it, and back, and past again)
    away = least - abs(dev) + p.turn_error_deg
    target = wrap360(h - sign * away)
    cmd = ROTATE_LEFT if sign > 0 else ROTATE_RIGHT
    turn_prompt(c, t, out, cmd, target, deviation_deg(target, h), walking=False)


def unsettled_near_something(c: GuideContext, t: float, pos: tuple[float, float]) -> bool:
    """Wait before sending off from beside something until the stand point has settled.

    Next to furniture or a wall a 10-30 cm error in where the user stands decides between a
    clear walk and one into it, and the fixes just after a stop are the worst of all (the
    positioner's track walks on for a moment after the wearer stops). In simulated trips such
    send-offs came from one or two fixes 0.2-0.34 m off, read as a spot with less room than the
    body, and walked people into the table or wall beside them (lab, 200 trips: one of five
    collisions; clinic, 40 trips: two of four collisions within 4 s of a send-off). So there, a
    prompt waits until the fixes since they stopped span ``stand_settle_s``, for at most twice
    that (a stand point the fixes keep resetting would otherwise hold the trip for ever).
    """
    m, p, st = c.motion, c.p, c.steer
    if p.stand_settle_s <= 0.0 or c.probe.room_at(pos) >= p.body_radius_m + p.safety_buffer_m:
        st.settle_from_t = None
        return False
    if m.stand_span_s >= p.stand_settle_s:
        st.settle_from_t = None
        return False
    if st.settle_from_t is None:
        st.settle_from_t = t
    if t - st.settle_from_t >= 2.0 * p.stand_settle_s:
        st.settle_from_t = None
        return False
    return True


def reachable_way(
    c: GuideContext,
    heading: float,
    route_way: float,
    least_deg: float,
    clear: Callable[[float], bool],
) -> float | None:
    """The clear way nearest the route's that a turn on the spot of at least ``least_deg`` reaches.

    Only ways within ``walk_on_deg`` of the route's way count (from there walking corrections
    take the rest); ``None`` when there is none.
    """
    best: tuple[float, float] | None = None
    for sign in (1, -1):
        a = least_deg
        while a <= 180.0:
            b = wrap360(heading + sign * a)
            off = abs(deviation_deg(route_way, b))
            if off <= c.p.walk_on_deg and clear(b):
                if best is None or off < best[0]:
                    best = (off, b)
                break
            a += SEARCH_STEP_DEG
    return None if best is None else best[1]
