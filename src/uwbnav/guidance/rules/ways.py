"""Which way to send someone: along the route, as far as a straight walk goes, kept clear."""

from __future__ import annotations

import math

from uwbnav.frames import bearing_deg, heading_vector
from uwbnav.guidance.clearance_probe import SEARCH_STEP_DEG, Length
from uwbnav.guidance.rules.context import GuideContext
from uwbnav.guidance.rules.pacing import pace_mps, relax_level


def pursuit(c: GuideContext, pos: tuple[float, float], s_m: float) -> float:
    """Pure pursuit: the bearing from ``pos`` to the route point ``lookahead_m`` on from ``s_m``."""
    g, p = c.geom, c.p
    tx, ty = g.point_at(s_m + p.lookahead_m)
    if math.hypot(tx - pos[0], ty - pos[1]) < 1e-6:
        tx, ty = g.goal
    if math.hypot(tx - pos[0], ty - pos[1]) < 1e-6:
        return c.motion.heading if c.motion.heading is not None else 0.0
    return bearing_deg(tx - pos[0], ty - pos[1])


def far_way(c: GuideContext, pos: tuple[float, float]) -> float:
    """The bearing to the farthest route point a body can walk to straight from ``pos``.

    A standing user is sent along the route as far as it can be walked in one line: a grid
    route's short first legs and zig-zags would otherwise put its first corner within the
    distance a turn prompt needs, and the walk-off would end at a wall the route turns
    before (the pursuit point, ``lookahead_m`` on, is the floor).
    """
    g, p, tr = c.geom, c.p, c.trip
    key = (round(pos[0], 2), round(pos[1], 2), round(tr.s, 2))
    cached = c.steer.far_cache
    if cached is not None and cached[0] is g and cached[1] is c.probe and cached[2] == key:
        return cached[3]
    way = pursuit(c, pos, tr.s)
    if c.probe.known:
        need = c.probe.need_m(pos, p.body_radius_m + p.safety_buffer_m)
        s_m = tr.s + p.lookahead_m
        end = min(g.length_m, tr.s + p.far_way_m)
        while s_m <= end + 1e-9:
            q = g.point_at(s_m)
            if math.hypot(q[0] - pos[0], q[1] - pos[1]) > 0.3:
                if not c.probe.chord_clear(pos, q, need):
                    break
                way = bearing_deg(q[0] - pos[0], q[1] - pos[1])
            s_m += 0.25
    c.steer.far_cache = (g, c.probe, key, way)
    return way


def safe_bearing(c: GuideContext, pos: tuple[float, float], desired: float) -> float:
    """The bearing nearest ``desired`` that stays clear even if carried out ``cone_deg`` off."""
    p = c.p
    if not c.probe.known:
        return desired
    need = c.probe.need_m(pos, p.body_radius_m + p.safety_buffer_m)
    dist = pace_mps(c) * p.cone_s
    got = c.probe.bearing_with_run(
        pos, desired, need, dist, spread_deg=p.cone_deg, max_off_deg=p.max_lean_deg
    )
    return desired if got is None else got


def go_need_m(c: GuideContext, pos: tuple[float, float]) -> float:
    """Room the walk off must keep; after repeated tries without a way, a little less."""
    p = c.p
    want = p.body_radius_m + p.safety_buffer_m * (1.0, 0.5, 0.2)[relax_level(c)]
    return c.probe.need_m(pos, want)


def fan_clear(
    c: GuideContext,
    pos: tuple[float, float],
    heading: float,
    sign: int,
    need: float,
    walk: Length,
    read_deg: tuple[float, float],
) -> bool:
    """Every heading a turn of ``read_deg`` (toward ``sign``) may leave the user on is clear.

    Clear means a walk of ``walk`` metres from ``pos`` keeping ``need`` of room, along each ray of
    the fan at the search step.
    """
    lo, hi = read_deg
    a = lo
    while a <= hi + 1e-9:  # the fan is the spread: each of its rays exactly
        if not c.probe.walk_clear(pos, heading + sign * a, need, walk):
            return False
        a += SEARCH_STEP_DEG
    return True


def walk_needed_m(c: GuideContext, pos: tuple[float, float], bearing: float, walk: float) -> float:
    """The clear walk a send-off along ``bearing`` from ``pos`` needs: ``walk``, or less toward the goal.

    Near the end of the route (the goal within ``walk`` plus the arrival radius along it), a
    line that passes within ``goal_walk_share`` of the arrival radius of the goal needs to be
    clear only up to its point nearest the goal (at least ``go_min_m``): "arrived" is said so
    that the person stops inside the radius, before that point, and the look-ahead counts
    furniture beyond the goal as the route's while arrival can still stop them. A goal just inside a door with a table beyond it had no way clear for the whole walk
    off, and people stood in front of the door being turned to and fro.
    """
    g, p = c.geom, c.p
    if g.length_m - c.trip.s > walk + p.arrival_radius_m:
        return walk
    ux, uy = heading_vector(bearing)
    gx, gy = g.goal[0] - pos[0], g.goal[1] - pos[1]
    along = gx * ux + gy * uy
    if along <= 0.0 or abs(gx * uy - gy * ux) > p.goal_walk_share * p.arrival_radius_m:
        return walk
    return min(walk, max(p.go_min_m, along))
