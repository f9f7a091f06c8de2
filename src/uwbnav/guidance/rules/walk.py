"""WALK: quiet unless a corner comes, the user drifts off the route, or they stopped.

A walking user is corrected only when they would otherwise drift off the route or head well
away from it, and only once the last correction could have taken effect; a correction heading
for something the route does not explain is said at once, and a big turn toward something is
a "Stop." (a walking turn would come too late). A corner is turned as they walk only where
every amount the turn may be carried out by leaves a clear way on; otherwise on the spot, at it.
"""

from __future__ import annotations

from uwbnav.frames import deviation_deg, heading_vector
from uwbnav.guidance.deviation import (
    GO_STRAIGHT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    SLIGHT_LEFT,
    SLIGHT_RIGHT,
    classify,
)
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.corners import corner_soon, next_corner
from uwbnav.guidance.rules.lookahead import run_ahead
from uwbnav.guidance.rules.pacing import (
    chime_endable_deg,
    least_rotation_deg,
    speed_now,
    stop_dist_m,
    walk_off_m,
)
from uwbnav.guidance.rules.prompts import correction, halt, turn_prompt
from uwbnav.guidance.rules.ways import fan_clear, go_need_m, pursuit, safe_bearing
from uwbnav.guidance.voice import clock_of


def step(c: GuideContext, t: float, out: list[Out]) -> None:
    """Guide a walking user (see the module docstring)."""
    m, p, g, st = c.motion, c.p, c.geom, c.steer
    assert m.pos is not None and m.heading is not None
    if not m.walking:
        go = st.go_heard_t
        # told to go, they set off a reaction after hearing it; not by then: not heard
        if go is None or t >= go + c.reaction.delay_s + p.setoff_grace_s:
            c.to_orient()
            st.quiet_until = max(st.quiet_until, t)
            return
        # setting off: corners and corrections wait for a measured pace and the heading of the
        # first steps (a corner's prompt timed at a guessed pace lands wherever the guess was
        # wrong); the look-ahead stop covers them meanwhile
        return
    st.go_heard_t = None
    if corner(c, t, out):
        return
    run, explained = run_ahead(c, t)
    # heading for something the route does not explain: correct now rather than stop later,
    # once the last direction prompt has at least been heard
    urgent = (
        run < explained - p.expected_slack_m
        and run < stop_dist_m(c) * p.urgent_stop_share
        and t >= st.dir_heard_t + c.reaction.delay_s
    )
    if t < st.quiet_until and not urgent:
        return
    if not urgent and corner_soon(c, t):
        return  # the corner's own turn is about to be said: a nudge now would be undone by it
    # where the user will be when a correction said now takes effect
    horizon = c.voice.length_s(SLIGHT_LEFT) + c.reaction.delay_s + p.effect_s
    d = m.speed_mps * horizon
    ux, uy = heading_vector(m.heading)
    ahead = (m.pos[0] + ux * d, m.pos[1] + uy * d)
    _, off_ahead = g.locate(ahead, c.trip.s, p.locate_window_m + p.lookahead_m + d)
    want = safe_bearing(c, m.pos, pursuit(c, m.pos, c.trip.s))
    dev = deviation_deg(want, m.heading)
    if not urgent and abs(dev) <= p.straight_deg and abs(off_ahead) <= p.drift_m:
        return
    if abs(dev) <= p.hysteresis_deg:
        return  # drifting, but already heading back
    cmd = classify(dev, None, p)
    if cmd == GO_STRAIGHT:
        cmd = SLIGHT_RIGHT if dev > 0 else SLIGHT_LEFT
    if urgent and cmd not in (SLIGHT_LEFT, SLIGHT_RIGHT):
        # heading for something with a big turn to make: a walking turn would come too late
        halt(c, t, out)
        return
    if cmd in (SLIGHT_LEFT, SLIGHT_RIGHT):
        if c.voice.since(cmd, t) < p.effect_s + c.reaction.delay_s and not urgent:
            return
        correction(c, t, out, cmd)
        return
    turn_prompt(c, t, out, cmd, want, dev, walking=True)


def corner(c: GuideContext, t: float, out: list[Out]) -> bool:
    """A real corner ahead: its turn, timed to be carried out at the corner.

    A turn as they walk where every amount it may be carried out by leaves a clear way on;
    otherwise (a door frame, a corridor's end) a turn on the spot at the corner, which the
    chime ends exactly.
    """
    m, p, g = c.motion, c.p, c.geom
    assert m.pos is not None and m.heading is not None
    k = next_corner(c)
    if k is None:
        return False
    # the way out as walked from the corner: clear of what the straight line to the route
    # point beyond would cut through (a grid route's zig-zags round a door frame)
    corner_xy = g.points[k]
    target = safe_bearing(c, corner_xy, g.bearing_out(k, p.bend_span_m))
    dev = deviation_deg(target, m.heading)
    cmd = classify(dev, None, p)
    if cmd in (GO_STRAIGHT, SLIGHT_LEFT, SLIGHT_RIGHT):
        return False  # already heading about the way out: pursuit takes it
    rotate = ROTATE_RIGHT if dev > 0 else ROTATE_LEFT
    v, dist = speed_now(c, t), g.distance_to(m.pos, k)
    # a walking turn is said its airtime and a reaction before the corner, less corner_lead_m;
    # a turn on the spot so that they stop about at the corner: the prompt, their reaction, and
    # their halt (slowing evenly, a halt covers half the ground of walking on for as long)
    walk_due = (
        dist
        <= v * (c.voice.length_s(f"{cmd}_clock", command=cmd, clock=clock_of(dev)) + c.reaction.delay_s)
        + p.corner_lead_m
    )
    spot_due = dist <= v * (c.voice.length_s(rotate) + c.reaction.delay_s + 0.5 * p.halt_time_s)
    if not (walk_due or spot_due):
        return False  # neither is due yet: the map checks below wait for the corner to near
    to_goal = g.length_m - g.cum_m[k]
    walk = min(walk_off_m(c), to_goal)
    # on the spot only where the chime can end the turn near enough the way to walk on from (it
    # cannot end one sooner than a reaction at the turning rate), and where, once turned, they
    # can be sent off along the way out: in a tight spot a stop at the corner leaves them
    # standing with nowhere clear to go, while a walking turn keeps them going under the
    # look-ahead's watch
    on_spot = cmd == rotate or (
        abs(dev) >= least_rotation_deg(c) - p.walk_on_deg
        and not walking_turn_clear(c, corner_xy, m.heading, dev, to_goal)
        and c.probe.walk_clear(corner_xy, target, go_need_m(c, corner_xy), walk)
    )
    if not (spot_due if on_spot else walk_due):
        return False
    if on_spot:
        cmd = rotate
    # this corner and the zig-zag waypoints of the same bend are taken by this one turn
    c.trip.corners_done.update(j for j in range(k, g.last_index) if g.cum_m[j] - g.cum_m[k] <= p.bend_span_m)
    turn_prompt(c, t, out, cmd, target, dev, walking=not on_spot)
    return True


def walking_turn_clear(
    c: GuideContext, at: tuple[float, float], heading: float, dev: float, to_goal_m: float
) -> bool:
    """Every way a walking turn of ``dev`` may end on, from ``at``, is clear for a stop.

    People turn by their own amount (a "turn" is read as anything from a bend to more than a
    right angle) unless the chime ends it first, and the chime cannot end it sooner than the
    turning rate times its airtime and a simple reaction: the turn may land anywhere from the
    least of those readings to past the target by that. Checked as far as a stop takes, or
    the goal (``to_goal_m`` on from the corner) if that is nearer: arrival stops them there.
    """
    p = c.p
    sign = 1 if dev > 0 else -1
    lo = min(abs(dev), p.turn_read_min_deg)
    hi = max(abs(dev) + p.turn_error_deg, chime_endable_deg(c, p.walk_turn_dps))
    need = c.probe.need_m(at, p.body_radius_m + p.danger_buffer_m)
    return fan_clear(c, at, heading, sign, need, min(stop_dist_m(c, margin=False), to_goal_m), (lo, hi))
