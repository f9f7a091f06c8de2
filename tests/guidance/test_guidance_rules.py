"""The guide's rules one at a time, on a shared context (``uwbnav.guidance.rules``)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from uwbnav.guidance import Catalog, GuidanceParams, Guide
from uwbnav.guidance.rules import chime_learning, corners, halt, lookahead, orient, pacing
from uwbnav.guidance.rules.context import GuideContext, Steering, TripProgress
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import STOP_TONE
from uwbnav.records import Fix, Route, Say

CAT = Catalog.load()
Z_ROUTE = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 4.0), (4.0, 4.0), (4.0, 14.0)), length_m=18.0)


class FixedTiming:
    def length_s(self, say: Say) -> float:
        return 0.3 if say.tone else 1.0

    def heard_at(self, say: Say) -> float:
        return say.t + self.length_s(say)


def guide(params: GuidanceParams | None = None, clearance=None) -> Guide:
    g = Guide(params or GuidanceParams(), CAT, "en")
    g.set_speech(FixedTiming())
    if clearance is not None:
        g.set_clearance(clearance)
    g.on_fix(Fix(t=0.0, x_m=0.0, y_m=0.0, z_m=1.7, method="filter", valid=True, error_m=0.05))
    g.on_heading(0.0, 0.0)
    g.set_route(Z_ROUTE, "Door", 0.0)
    return g


def test_the_safe_stop_reaction_is_a_slow_one_until_two_of_the_persons_are_measured():
    c = guide().context
    slow = c.reaction.simple_share_now * c.p.safe_delay_prior_s
    assert pacing.safe_simple_delay_s(c) == pytest.approx(max(c.reaction.simple_delay_s, slow))
    for t0 in (10.0, 20.0):  # two quick turns begun 0.5 s after their prompt was heard
        c.reaction.prompted(t0, 1, 0.0, turning=False)
        c.reaction.on_heading(t0 + 0.5 + c.reaction.onset_deg / c.reaction.nominal_turn_dps, 30.0)
    assert len(c.reaction.samples) == 2
    assert pacing.safe_simple_delay_s(c) == pytest.approx(c.reaction.simple_delay_s)
    assert pacing.safe_simple_delay_s(c) < slow


def test_the_stop_distance_of_a_straight_walk_keeps_the_margin_a_walking_turns_does_not():
    c = guide().context
    v = max(c.motion.speed_mps, pacing.pace_mps(c))
    gap = pacing.stop_dist_m(c) - pacing.stop_dist_m(c, margin=False)
    assert gap == pytest.approx(v * c.p.stop_margin_s)
    bare = v * (c.voice.length_s("stop", tone=STOP_TONE) + pacing.safe_simple_delay_s(c) + c.p.halt_time_s)
    assert pacing.stop_dist_m(c, margin=False) == pytest.approx(bare)


def test_the_look_ahead_can_be_set_to_see_a_post_just_beside_the_heading():
    # a post 0.33 m to the right of the line walked, 2 m ahead: the heading's own ray passes
    # it with 3 cm beyond the body's room to spare, a wobble of a couple of degrees does not
    def clearance(x, y):
        return math.hypot(x - 0.33, y - 2.0)

    alone = guide(clearance=clearance).context
    assert alone.p.lookahead_spread_deg == 0.0  # off by default: the heading alone
    assert lookahead.heading_run_m(alone) > 5.0
    wide = guide(GuidanceParams(lookahead_spread_deg=2.0), clearance=clearance).context
    assert lookahead.heading_run_m(wide) < 2.0
    assert lookahead.heading_run_m(wide, spread=False) > 5.0  # what a notice waits for


def test_a_send_off_beside_something_waits_for_the_stand_point_to_settle():
    # the user stopped 0.2 m from a wall to the east (less room than the body and its buffer)
    c = guide(clearance=lambda x, y: 0.2 - x).context
    c.state = TripState.ORIENT
    c.motion.on_feet(0.0, "standing")
    out: list = []
    orient.step(c, 0.0, out)
    assert out == [] and c.state == TripState.ORIENT  # one fix: not yet a place to go from
    t = 0.0
    for i in range(1, 12):  # standing fixes for 1.1 s
        t = 0.1 * i
        c.motion.on_heading(t, 0.0)
        c.motion.on_fix(t, 0.0, 0.0, 0.05)
        c.motion.on_feet(t, "standing")
    assert c.motion.stand_span_s >= c.p.stand_settle_s
    orient.step(c, t, out)
    assert out  # settled: a prompt now
    # in the open nothing waits, and a stand point the fixes keep resetting holds it 2x at most
    open_c = guide(clearance=lambda x, y: 5.0).context
    open_c.state = TripState.ORIENT
    assert not orient.unsettled_near_something(open_c, 0.0, (0.0, 0.0))
    assert orient.unsettled_near_something(c, 10.0, (0.0, 0.0)) is False  # settled
    c.motion._stand.reset()
    assert orient.unsettled_near_something(c, 20.0, (0.0, 0.0))
    assert not orient.unsettled_near_something(c, 20.0 + 2.0 * c.p.stand_settle_s, (0.0, 0.0))


def _standing_before_a_goal(goal_y: float) -> list[str]:
    """What a user standing at (0, 0) facing north hears, the route ending at (0, goal_y) and a
    table across the way 2.2 m ahead (a goal just inside a door, furniture beyond it)."""
    g = Guide(GuidanceParams(), CAT, "en")
    g.set_speech(FixedTiming())
    g.set_clearance(lambda x, y: 2.2 - y)
    g.on_fix(Fix(t=0.0, x_m=0.0, y_m=0.0, z_m=1.7, method="filter", valid=True, error_m=0.05))
    g.on_heading(0.0, 0.0)
    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, goal_y)), length_m=goal_y)
    g.set_route(route, "Door", 0.0)
    c = g.context
    c.state = TripState.ORIENT
    c.motion.on_feet(0.0, "standing")
    out: list = []
    orient.step(c, c.steer.quiet_until, out)  # once the trip's first words were heard
    return [o.command for o in out]


def test_a_walk_toward_a_near_goal_need_only_reach_it_not_the_whole_walk_off():
    c = guide().context
    walk = pacing.walk_off_m(c)
    assert 2.2 - c.p.body_radius_m - c.p.safety_buffer_m < walk  # the table is nearer than a walk off
    # the goal 1.5 m ahead: straight on reaches it before the table, and "arrived" stops them
    assert _standing_before_a_goal(1.5) == ["go_straight"]
    # beyond the table (the route goes on past it): no walk off that way, so no "go"
    assert "go_straight" not in _standing_before_a_goal(6.0)


def test_boxed_in_with_nothing_clear_toward_the_route_the_way_out_is_back():
    # walls 0.6 m ahead and to both sides, the route straight ahead (north): only south is clear
    c = guide(clearance=lambda x, y: min(0.6 - y, 0.6 - x, 0.6 + x)).context
    c.state = TripState.ORIENT
    c.motion.on_feet(0.0, "standing")
    out: list = []
    orient.step(c, c.steer.quiet_until, out)
    assert [o.command for o in out] in (["rotate_left"], ["rotate_right"])
    assert c.steer.watch is not None
    assert abs(c.steer.watch.target_deg - 180.0) <= 10.0  # turned round, not to and fro


def test_without_fixes_the_look_ahead_counts_the_walk_since_the_last_one():
    wall = {"y": 99.0}
    c = guide(clearance=lambda x, y: wall["y"] - y).context
    t = 0.0
    for i in range(21):  # walking north at 1 m/s up to (0, 0)
        t = 0.1 * i
        c.motion.on_heading(t, 0.0)
        c.motion.on_fix(t, 0.0, -2.0 + 0.1 * i, 0.05)
    assert c.motion.walking
    # the wall just beyond a stop's distance and the body's room: no danger at the last fix
    wall["y"] = pacing.stop_dist_m(c) + c.p.body_radius_m + c.p.danger_buffer_m + 0.3
    assert not lookahead.danger_ahead(c, t)
    assert not lookahead.danger_ahead(c, t + 0.2)  # a fix or two late is the usual scatter
    assert lookahead.danger_ahead(c, t + 0.5)  # half a second without one: they walked on


def test_corners_further_than_the_corner_horizon_are_not_looked_at_yet():
    near = guide().context
    assert corners.next_corner(near) == 1  # the bend 4 m on
    far = guide(dataclasses.replace(GuidanceParams(), corner_horizon_m=3.0)).context
    assert corners.next_corner(far) is None


def test_a_wall_beyond_the_next_corner_is_explained_by_the_route_not_a_danger():
    # a wall 0.5 m beyond the first corner, walking north along the first leg
    g = guide(clearance=lambda x, y: 5.0 if y < 4.4 else 0.0)
    c = g.context
    c.motion.on_fix(0.1, 0.0, 0.0, 0.05)
    run, explained = lookahead.run_ahead(c, 0.1)
    assert explained == pytest.approx(4.0, abs=0.05)
    assert run < 5.0
    assert not lookahead.danger_ahead(c, 0.1)  # standing, and the route explains it anyway


def test_halt_says_stop_again_when_it_was_not_acted_on_and_danger_is_still_ahead():
    c = guide(clearance=lambda x, y: 5.0 if y < 1.5 else 0.0).context
    c.state = TripState.HALT
    c.steer = Steering(halt_heard_t=0.0)
    # still walking north at 0.8 m/s toward the wall well after even a slow stop would have landed
    t = 0.0
    for i in range(40):
        t = 0.1 * i
        c.motion.on_heading(t, 0.0)
        c.motion.on_fix(t, 0.0, -2.0 + 0.08 * i, 0.05)
    out: list = []
    halt.step(c, t, out)
    assert [o.command for o in out] == ["stop"]
    assert c.state == TripState.HALT and c.steer.halt_heard_t is not None and c.steer.halt_heard_t > t


def test_a_new_trip_forgets_progress_and_steering_but_keeps_the_person():
    g = guide()
    c: GuideContext = g.context
    c.reaction.on_simple_reaction(0.3, 0.6)
    learnt = list(c.reaction.samples)
    c.steer.orient_tries = 3
    g.clear()
    assert c.trip == TripProgress() and c.steer == Steering() and c.state == TripState.IDLE
    assert list(c.reaction.samples) == learnt


def _watch_verdicts(react_s: float) -> list[str]:
    # "Rotate left." heard at 1.0 s while the person still turns right from the last prompt
    # (at 60°/s until their reaction to the new one, at 1.8 s, then left)
    from uwbnav.guidance.turn_watch import TurnWatch

    w = TurnWatch("rotate_left", -1, 270.0, 0.0, 0.0, 1.0, False)
    verdicts, h, t = [], 0.0, 0.0
    while t < 3.0:
        t = round(t + 0.05, 2)
        rate = 60.0 if t < 1.8 else -60.0
        h = (h + rate * 0.05) % 360.0
        v = w.step(t, h, rate, 0.0, lead_s=0.5, margin_deg=5.0, start_s=3.0, react_s=react_s)
        verdicts.append(v)
        if v != "wait":
            break
    return verdicts


def test_a_turn_the_other_way_before_the_person_could_react_is_not_a_mix_up():
    assert _watch_verdicts(react_s=0.0)[-1] == "wrong_way"  # the old reading: re-prompted at once
    assert "wrong_way" not in _watch_verdicts(react_s=1.0)


def _walking_to_the_corner(clearance) -> tuple[GuideContext, float]:
    """Walk north at 0.8 m/s up Z_ROUTE's first leg toward its right-angle corner at (0, 4)."""
    c = guide(clearance=clearance).context
    c.state = TripState.WALK
    t = 0.0
    for i in range(21):
        t = 0.1 * i
        c.motion.on_heading(t, 0.0)
        c.motion.on_fix(t, 0.0, 1.0 + 0.08 * i, 0.05)
    return c, t


def _corner_prompt(clearance) -> tuple[list[str], bool | None]:
    """The corner's prompt (commands said) and whether its turn is watched as a walking one."""
    from uwbnav.guidance.rules import walk

    c, t = _walking_to_the_corner(clearance)
    out: list = []
    assert walk.corner(c, t, out)
    watch = c.steer.watch
    return [o.command for o in out], None if watch is None else watch.walking


def test_a_corner_in_the_open_is_turned_while_walking():
    assert _corner_prompt(lambda x, y: 5.0) == (["turn_right"], True)


def test_a_corner_where_a_loosely_read_turn_would_meet_a_wall_is_turned_on_the_spot():
    # an L of 1.2 m corridors: north along x = 0, then east along y = 4
    def corridors(x: float, y: float) -> float:
        north = 0.6 - abs(x) if y <= 4.6 else -1.0
        east = 0.6 - abs(y - 4.0) if x >= -0.6 else -1.0
        return max(0.0, north, east)

    # a "turn right" read as a bend (30°) would walk into the corridor's far wall: the turn is
    # one on the spot, at the corner, ended by the chime
    assert _corner_prompt(corridors) == (["rotate_right"], False)

    # where the way out is itself too short to send anyone along (a recess 0.8 m deep), a stop
    # at the corner would leave them with nowhere to go: the walking turn, under the look-ahead
    def recess(x: float, y: float) -> float:
        return corridors(x, y) if x < 0.8 else 0.0

    assert _corner_prompt(recess) == (["turn_right"], True)


def test_the_way_out_of_a_corner_keeps_clear_of_a_wall_the_straight_line_runs_along():
    from uwbnav.guidance.rules import walk

    # the route's way out of the corner runs 0.4 m from a wall's face on its right: a turn
    # ended 15° past it would walk into the wall, so the turn aims a little off it
    def wall_south_of_the_east_leg(x: float, y: float) -> float:
        return max(0.0, y - 3.6) if x > 0.6 else 5.0

    c, t = _walking_to_the_corner(wall_south_of_the_east_leg)
    assert c.geom.bearing_out(1, c.p.bend_span_m) == pytest.approx(90.0)
    assert walk.corner(c, t, [])
    assert c.steer.watch is not None
    assert 45.0 < c.steer.watch.target_deg < 90.0  # leans north, away from the wall


def _chimed_turn_stops_at(turned_deg: float, asked_deg: float) -> list[float]:
    """A turn on the spot of ``asked_deg`` to the right, chimed at 2.0 s (heard 2.3 s), at rest
    after ``turned_deg`` from 3.0 s on; returns the simple-reaction shares learnt from it."""
    c = guide().context
    c.steer.chime_heard = (2.3, 1, 1.0)
    c.steer.chime_turn = (1.0, 0.0, asked_deg)
    t = 1.0
    while t < 4.5:
        t = round(t + 0.05, 3)
        h = min(turned_deg, turned_deg * (t - 1.0) / 2.0)  # turning until 3.0 s, then still
        c.motion.on_heading(t, h)
        chime_learning.watch_chime_reaction(c, t)
    assert c.steer.chime_heard is None  # the stop was seen
    return list(c.reaction._stops)


def test_a_chimed_turn_that_stops_near_its_target_teaches_the_simple_reaction():
    assert len(_chimed_turn_stops_at(100.0, 110.0)) == 1


def test_a_turn_that_stops_well_short_of_its_target_was_the_persons_own_stop_not_a_reaction():
    # they stopped 0.7 s after hearing the chime, 60° short of where it was timed to end the
    # turn: their own amount ran out. Taken as a reaction it would read a simple delay of 0.7
    # of the choice delay, and every later chime would come late
    assert _chimed_turn_stops_at(100.0, 160.0) == []
