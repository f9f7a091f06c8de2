"""Guide behaviour, scripted step by step with explicit times (no clock anywhere).

The guide times everything from when a prompt will have been heard. Without a speaker mirror it
estimates that from the text (``EstimatedTiming``); :class:`FixedTiming` below pins it for tests
that need exact times.
"""

from __future__ import annotations

import json
import math

import pytest

from uwbnav.frames import wrap360
from uwbnav.guidance import Catalog, GuidanceParams, Guide, ReplanRequest
from uwbnav.guidance.rules.pacing import arrival_lead_s
from uwbnav.guidance.rules.ways import far_way
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import ARRIVAL_TONE, STOP_TONE
from uwbnav.records import Fix, Priority, Route, Say

CAT = Catalog.load()
P = GuidanceParams()
NORTH = Route(t=0.0, goal="door", waypoints=((0.0, 0.0), (0.0, 12.0)), length_m=12.0)
L_ROUTE = Route(t=0.0, goal="desk", waypoints=((0.0, 0.0), (0.0, 6.0), (5.0, 6.0)), length_m=11.0)


def fix(t, x, y, valid=True, error_m=0.05):
    return Fix(t=t, x_m=x, y_m=y, z_m=1.7, method="filter", valid=valid, error_m=error_m)


def says(outs):
    return [o.command for o in outs if isinstance(o, Say)]


class FixedTiming:
    """Every phrase takes ``phrase_s``, a tone ``tone_s``; the speaker is never busy."""

    def __init__(self, phrase_s: float = 1.0, tone_s: float = 0.2) -> None:
        self.phrase_s, self.tone_s = phrase_s, tone_s

    def length_s(self, say: Say) -> float:
        return self.tone_s if say.tone else self.phrase_s

    def heard_at(self, say: Say) -> float:
        return say.t + self.length_s(say)


def start(route=NORTH, heading=0.0, pos=(0.0, 0.0), lang="en", params=P, timing=None, clearance=None):
    g = Guide(params, CAT, lang)
    g.set_speech(timing or FixedTiming())
    if clearance is not None:
        g.set_clearance(clearance)
    g.on_fix(fix(0.0, *pos))
    g.on_heading(0.0, heading)
    return g, g.set_route(route, "Door", 0.0)


class Walk:
    """Feed heading at 20 Hz and fixes at 10 Hz along a scripted position/heading."""

    def __init__(self, g: Guide, t0: float = 0.0):
        self.g, self.t = g, t0
        self.log: list[tuple[float, str]] = []
        self.out: list = []

    def run(self, seconds, pos, heading, valid=True, fixes=True):
        n = round(seconds / 0.05)
        for _ in range(n):
            self.t = round(self.t + 0.05, 6)
            p = pos(self.t) if callable(pos) else pos
            h = heading(self.t) if callable(heading) else heading
            outs = self.g.on_heading(self.t, h)
            if fixes and round(self.t * 20) % 2 == 0:
                outs += self.g.on_fix(fix(self.t, *p, valid=valid))
                outs += self.g.tick(self.t)
            elif not fixes:
                outs += self.g.tick(self.t)
            self.out += outs
            self.log += [(self.t, o.command) for o in outs if isinstance(o, Say)]
        return self

    def says(self) -> list[Say]:
        return [o for o in self.out if isinstance(o, Say)]


# -- trip start ---------------------------------------------------------------------------------
def test_a_person_before_a_goal_with_a_table_beyond_it_is_sent_to_it_and_told_arrived():
    # the goal 1.5 m ahead, a table across the way 2.4 m ahead: straight on is short of the
    # whole walk off (only the ways along the table have it), but the walk to the goal is
    # clear: they are sent to it, not turned away from it, and told they arrived
    route = Route(t=0.0, goal="room", waypoints=((0.0, 0.0), (0.0, 1.5)), length_m=1.5)
    g, out = start(route=route, heading=0.0, clearance=lambda x, y: 2.4 - y)
    assert says(out) == ["go_straight"]
    w = Walk(g).run(6.0, lambda t: (0.0, min(1.1, 0.8 * max(0.0, t - 1.5))), 0.0)
    heard = [s.command for s in w.says()]
    assert heard[-2:] == ["arrived", "arrived"]  # the earcon, then the words
    # until their pace is known, a brisk walker's stop on "arrived" might not land short of
    # the table: the alert may come first, never a turn
    assert set(heard[:-2]) <= {"stop"}


def test_facing_the_way_the_trip_starts_with_go_straight_and_the_notice_waits_for_the_walk():
    g, out = start(heading=0.0)
    assert says(out) == ["go_straight"]  # the direction first; nothing delays it
    assert g.trip_state == TripState.WALK
    w = Walk(g).run(4.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    notices = [s for s in w.says() if s.command == "navigating_to"]
    assert len(notices) == 1 and notices[0].text == "Going to Door, 12 metres."
    assert notices[0].t > 1.5  # once they walk, when it cannot hold up a direction cue


def test_the_notice_is_not_started_where_arrival_is_due_within_it():
    # a corner 2 m on holds the notice back; the last leg is 4 m: said there, "Going to Door,
    # 6 metres." would still be playing at the goal (and "arrived" cuts it)
    route = Route(t=0.0, goal="door", waypoints=((0.0, 0.0), (0.0, 2.0), (4.0, 2.0)), length_m=6.0)
    g, _out = start(route=route, heading=0.0)

    def pos(t):
        d = 0.8 * max(0.0, t - 1.5)
        return (0.0, d) if d <= 2.0 else (min(4.0, d - 2.0), 2.0)

    w = Walk(g).run(9.0, pos, lambda t: 0.0 if pos(t)[1] < 2.0 else 90.0)
    cmds = [s.command for s in w.says()]
    assert "arrived" in cmds
    assert "navigating_to" not in cmds


def test_walking_into_open_floor_arrived_is_timed_by_the_likely_stop_not_a_slow_one():
    # 12 m north at 1 m/s, nothing beyond the goal: a slow stop would walk into nothing, so
    # "arrived" comes where this person will most likely stop (not a slow reaction early, which
    # leaves the many who react faster standing short of the goal)
    g, _out = start(heading=0.0)
    w = Walk(g).run(16.0, lambda t: (0.0, min(12.0, 1.0 * max(0.0, t - 1.5))), 0.0)
    said = [s.t for s in w.says() if s.command == "arrived"]
    assert said
    y_said = min(12.0, said[0] - 1.5)
    c = g.context
    typical = arrival_lead_s(c, said[0], typical=True)
    assert typical < arrival_lead_s(c, said[0])  # the prior person: a slow one is slower
    # the stop point said for lies inside the radius by the likely reaction, not the slow one
    edge = 12.0 - P.arrival_radius_m
    assert edge <= y_said + typical <= edge + 0.35  # a slow reaction's lead: ~0.4 m short of it


def test_facing_away_a_standing_user_is_turned_on_the_spot_not_sent_off():
    g, out = start(heading=180.0)
    cmds = says(out)
    assert cmds in (["rotate_left"], ["rotate_right"])
    assert out[0].priority == Priority.TURN
    assert g.trip_state == TripState.TURN
    assert "stop" not in cmds  # "Stop." is for danger only


def test_rotate_prompts_in_vietnamese():
    _g, out = start(heading=180.0, lang="vi")
    assert next(o.text for o in out if isinstance(o, Say)) in ("Quay trái.", "Quay phải.")


def test_a_turn_prompt_says_where_it_ends_as_a_clock_face():
    g = Guide(P, CAT)
    s = g.voice.say(0.0, "turn_left_clock", [], command="turn_left", clock=9)
    assert s.command == "turn_left" and s.text == "Turn left, to 9 o'clock."


def test_unreachable_route_says_so_and_stays_idle():
    g = Guide(P, CAT)
    out = g.set_route(Route(t=0, goal="x", waypoints=(), length_m=0.0, reason="unreachable"), "Door", 0.0)
    assert says(out) == ["no_route"] and g.state == "idle"


# -- turning on the spot: closed loop, ended by the chime -------------------------------------
def _rotating_user(heard_t: float, delay_s: float, rate_dps: float, start_deg: float, sign: int):
    """Heading of a user who starts turning ``delay_s`` after hearing, until told to stop."""
    state = {"stop_t": None}

    def heading(t: float) -> float:
        end = state["stop_t"] if state["stop_t"] is not None else t
        turning = max(0.0, min(t, end) - (heard_t + delay_s))
        return wrap360(start_deg + sign * rate_dps * turning)

    return heading, state


def test_a_rotation_is_ended_by_the_chime_from_the_measured_heading():
    g, out = start(heading=180.0, timing=FixedTiming(phrase_s=1.0, tone_s=0.2))
    sign = 1 if out[0].command == "rotate_right" else -1
    heading, state = _rotating_user(1.0, 0.8, 70.0, 180.0, sign)
    w = Walk(g)
    chime_t = None
    for _ in range(120):
        w.run(0.05, (0.0, 0.0), heading)
        chimes = [s for s in w.says() if s.command == "stop_turning"]
        if chimes and chime_t is None:
            chime_t = chimes[0].t
            # the person stops a chime's airtime and a simple reaction after it
            state["stop_t"] = chime_t + 0.2 + 0.8 * 0.8
    assert chime_t is not None, says(w.out)
    chime = next(s for s in w.says() if s.command == "stop_turning")
    assert chime.tone == "confirm" and chime.priority == Priority.TURN
    # said before the target was reached, by about the turning rate times the lead
    assert heading(chime_t) != pytest.approx(0.0, abs=5.0)
    final = heading(100.0)
    assert abs(((final + 180.0) % 360.0) - 180.0) <= 30.0  # ends near north (the way)
    # then, checked standing, the walk off in words
    assert "go_straight" in [c for _, c in w.log]
    assert "stop" not in [c for _, c in w.log]


def test_a_turn_never_begun_is_said_again_only_after_the_person_could_have_acted():
    g, out = start(heading=180.0, timing=FixedTiming(phrase_s=1.0))
    first = out[0].command
    w = Walk(g).run(10.0, (0.0, 0.0), 180.0)  # the person does not move at all
    repeats = [t for t, c in w.log if c == first]
    assert repeats, w.log
    assert repeats[0] >= 1.0 + P.turn_start_s - 0.06  # heard at 1.0, then the turn start window
    assert len(repeats) <= 2  # calm: not every few ticks


# -- walking ----------------------------------------------------------------------------------
def test_walking_straight_along_the_route_is_quiet():
    g, _ = start(heading=0.0)
    w = Walk(g).run(9.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    direction = [c for _, c in w.log if c not in ("navigating_to", "goal_distance")]
    assert direction == [], w.log


def test_drifting_off_gets_one_nudge_not_a_stream():
    g, _ = start(heading=0.0)
    # walking 25° right of the route, drifting off it
    w = Walk(g).run(6.0, lambda t: (0.34 * max(0.0, t - 1.5), 0.72 * max(0.0, t - 1.5)), 25.0)
    nudges = [t for t, c in w.log if c in ("slight_left", "turn_left")]
    assert nudges, w.log
    assert len(nudges) <= 2
    if len(nudges) == 2:
        assert nudges[1] - nudges[0] >= P.effect_s  # a second one only once the first could act


def test_a_corner_gets_its_turn_with_a_clock_face_before_it_and_the_chime_ends_it():
    g, _ = start(route=L_ROUTE, heading=0.0)

    def pos(t):
        return (0.0, min(6.0, 0.8 * max(0.0, t - 1.5)))

    w = Walk(g).run(8.0, pos, 0.0)
    turns = [s for s in w.says() if s.command == "turn_right"]
    assert turns, w.log
    assert "3 o'clock" in turns[0].text
    assert pos(turns[0].t)[1] < 6.0 - 0.3  # said before the corner, to be carried out at it


def test_something_ahead_gets_the_stop_alert_then_a_route_from_where_the_user_stands():
    # a wall across the route 3 m ahead (the map changed): clearance drops to 0 there
    def clearance(x, y):
        return max(0.0, abs(y - 3.0) - 0.1) if abs(x) < 2.0 else 2.0

    g, _ = start(heading=0.0, clearance=clearance)
    w = Walk(g).run(3.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    stops = [s for s in w.says() if s.command == "stop"]
    assert stops, w.log
    assert stops[0].tone == "alert" and stops[0].priority == Priority.SAFETY
    y_stop = 0.8 * max(0.0, w.t - 1.5)
    w.run(4.0, (0.0, y_stop), 0.0)  # they stand
    assert any(isinstance(o, ReplanRequest) and o.reason == "stopped" for o in w.out)


def test_off_route_asks_for_a_new_route_without_a_word():
    g, _ = start(heading=0.0)
    w = Walk(g).run(2.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    n = len(w.log)
    w.run(3.0, (1.5, 0.5), 0.0)  # a fix far to the side of the route
    assert any(isinstance(o, ReplanRequest) and o.reason == "off_route" for o in w.out)
    assert "off_route" not in [c for _, c in w.log[n:]]


# -- safety and arrival -----------------------------------------------------------------------
def test_invalid_fixes_never_steer_and_then_position_lost():
    g, _ = start(heading=0.0)
    w = Walk(g).run(3.0, (0.0, 0.0), 0.0, valid=False)
    assert "position_lost" in [c for _, c in w.log]
    assert g.state == "lost"
    n = len(w.log)
    w.run(0.15, (0.0, 0.0), 0.0)  # one good fix is not enough to resume
    assert g.state == "lost"
    w.run(1.0, (0.0, 0.0), 0.0)
    assert "position_back" in [c for _, c in w.log[n:]]
    assert g.state == "navigating"


def test_arrival_is_an_earcon_at_once_then_the_words_and_needs_several_fixes():
    g, _ = start(route=Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 3.0)), length_m=3.0), heading=0.0)
    # walking up to the goal at 0.8 m/s, then standing inside the radius
    w = Walk(g).run(6.0, lambda t: (0.0, min(2.3, 0.8 * max(0.0, t - 1.5))), 0.0)
    arrived = [s for s in w.says() if s.command == "arrived"]
    assert len(arrived) == 2
    assert arrived[0].tone == "arrived" and arrived[0].priority == Priority.ARRIVAL
    assert arrived[1].tone is None and arrived[1].text == "Arrived at goal: Door."
    # said while walking in, early enough for a reaction: they stop about at the goal
    y_said = min(2.3, 0.8 * max(0.0, arrived[0].t - 1.5))
    assert 1.0 <= y_said <= 2.3
    assert g.state == "arrived"


def _walk_past_the_goal(wall_y: float, *, stops: bool, params=P):
    """A 3 m trip north at 0.8 m/s with a wall across at ``wall_y``.

    ``stops``: the walker stops 1 s after the arrival earcon is heard, else walks on to the wall.
    """
    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 3.0)), length_m=3.0)
    g, _ = start(route=route, heading=0.0, params=params, clearance=lambda x, y: max(0.0, wall_y - y))
    stop_t = [math.inf]

    def pos(t):
        return (0.0, min(wall_y - 0.1, 0.8 * max(0.0, min(t, stop_t[0]) - 1.5)))

    w = Walk(g)
    for _ in range(240):
        w.run(0.05, pos, 0.0)
        earcon = next((s for s in w.says() if s.tone == ARRIVAL_TONE), None)
        if stops and earcon is not None and stop_t[0] == math.inf:
            stop_t[0] = earcon.t + 0.2 + 1.0
    return g, w, pos


def test_someone_who_walks_on_after_arrived_toward_a_wall_hears_the_alert():
    # "arrived" missed (a cough, a noisy corridor): nothing else would stop them before the wall
    g, w, pos = _walk_past_the_goal(6.0, stops=False)
    said = w.says()
    arrived = next(s for s in said if s.command == "arrived")
    assert not [s for s in said if s.command == "stop" and s.t < arrived.t]
    alerts = [s for s in said if s.command == "stop" and s.t > arrived.t]
    assert alerts, [(s.t, s.command) for s in said]
    first = alerts[0]
    assert first.tone == STOP_TONE and first.priority == Priority.SAFETY
    # not while they could still be stopping on the earcon; in time to stop before the wall
    assert first.t >= arrived.t + 0.2 + 0.5
    assert pos(first.t)[1] + 0.8 * (0.35 + 1.6 + P.halt_time_s) < 6.0 - P.body_radius_m
    assert g.state == "arrived"  # the trip stays over: only the alert is said


def test_no_alert_after_arrived_for_someone_who_stopped_on_it_by_a_wall():
    # the goal by the window: they stop on the earcon a short way from it and stand there
    g, w, pos = _walk_past_the_goal(3.4, stops=True)
    said = w.says()
    arrived = next(s for s in said if s.command == "arrived")
    assert 3.4 - pos(w.t)[1] < 1.5  # they stand near the wall
    assert [s.command for s in said if s.t >= arrived.t] == ["arrived", "arrived"]
    assert g.context.trip.arrived_heard_t is None  # seen standing: the watch is over


def test_the_watch_after_arrival_can_be_turned_off():
    from dataclasses import replace

    _, w, _ = _walk_past_the_goal(6.0, stops=False, params=replace(P, arrived_watch_s=0.0))
    arrived = next(s for s in w.says() if s.command == "arrived")
    assert not [s for s in w.says() if s.command == "stop" and s.t > arrived.t]


def test_no_direction_prompt_for_a_standing_user_whose_arrival_is_being_confirmed():
    # the position comes back with the person standing inside the arrival radius, facing away:
    # "Arrived" follows in a few fixes, so a turn prompt first would only be contradicted
    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 8.0)), length_m=8.0)
    g, _ = start(route=route, heading=0.0)
    w = Walk(g).run(3.0, lambda t: (0.0, min(1.0, 0.8 * max(0.0, t - 1.5))), 0.0)
    w.run(3.0, (0.0, 1.0), 0.0, valid=False)
    assert [c for _, c in w.log][-2:] == ["stop", "position_lost"]
    w.run(3.0, (0.0, 7.3), 150.0)
    after = [c for t, c in w.log if t >= 6.0]
    assert after == ["position_back", "arrived", "arrived"]


def test_repeat_where_am_i_and_snapshot():
    g, _ = start(heading=0.0)
    w = Walk(g).run(1.0, (0.0, 0.0), 0.0)
    again = g.repeat_last(w.t)
    assert again and again[0].t == w.t
    where = g.where_am_i(w.t)
    assert where[0].command == "where_am_i" and "12 o'clock" in where[0].text
    snap = g.snapshot()
    json.dumps(snap)
    assert snap["trip_state"] in ("walk", "orient", "turn")


def test_the_guide_times_a_prompt_from_when_the_speaker_will_have_said_it():
    class Busy(FixedTiming):
        def heard_at(self, say):  # the speaker is busy for 2 s more before anything new
            return say.t + 2.0 + self.length_s(say)

    g, out = start(heading=180.0, timing=Busy())
    w = Walk(g).run(4.5, (0.0, 0.0), 180.0)
    # not begun: repeated only after heard (0 + 2 + 1) plus the turn start window
    repeats = [t for t, c in w.log if c == out[0].command]
    assert not repeats or repeats[0] >= 3.0 + P.turn_start_s - 0.06


def test_a_standing_user_is_sent_toward_the_farthest_route_point_in_one_straight_walk():
    # 1 m north, then 4 m east, in an open room: the first leg's corner is nearer than a turn
    # prompt could be said in; the walk cuts it, toward (4, 1) at about 76 deg
    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 1.0), (4.0, 1.0)), length_m=5.0)
    _, out = start(route=route, heading=75.0, clearance=lambda x, y: 5.0)
    assert says(out) == ["go_straight"]
    _, out = start(route=route, heading=5.0, clearance=lambda x, y: 5.0)
    assert says(out) != ["go_straight"]  # along the short first leg: turned toward the line first


def test_the_far_way_stops_where_the_straight_walk_would_leave_the_room():
    # route north 3 m, then east 3 m; a block fills the inside of the corner, so the walk
    # cannot cut it: the way stays north
    def clearance(x, y):
        return 0.0 if (0.4 < x < 3.0 and 0.0 < y < 2.6) else 1.0

    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 3.0), (3.0, 3.0)), length_m=6.0)
    g, _ = start(route=route, heading=0.0, clearance=clearance)
    assert abs(((far_way(g.context, (0.0, 0.0)) + 180.0) % 360.0) - 180.0) < 10.0
    g2, _ = start(route=route, heading=0.0, clearance=lambda x, y: 1.0)
    assert 20.0 < far_way(g2.context, (0.0, 0.0)) < 60.0  # open room: it cuts toward the second leg


def test_arrival_counts_the_phrase_still_playing_before_its_earcon():
    # the speaker is busy with a 1.5 s phrase: a walker keeps walking meanwhile, so the arrival
    # earcon comes later on the approach than when it plays at once -- never walking them
    # past the goal because the prompt's length was taken as its time of arrival
    class Playing(FixedTiming):
        busy_until = 0.0

        def heard_at(self, say):
            if say.tone == "arrived":
                return max(say.t, self.busy_until) + self.length_s(say)
            return say.t + self.length_s(say)

    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 4.0)), length_m=4.0)

    def arrival_y(busy: float) -> float:
        timing = Playing()
        g, _ = start(route=route, heading=0.0, timing=timing)
        timing.busy_until = 0.0
        w = Walk(g)
        w.run(1.5, (0.0, 0.0), 0.0)
        timing.busy_until = 1e9 if busy else 0.0

        def pos(t):
            return (0.0, min(3.6, 0.8 * (t - 1.5)))

        for _ in range(200):
            timing.busy_until = (w.t + busy) if busy else 0.0
            w.run(0.05, pos, 0.0)
            arrived = [s for s in w.says() if s.command == "arrived"]
            if arrived:
                return pos(arrived[0].t)[1]
        raise AssertionError(w.log)

    assert arrival_y(1.5) < arrival_y(0.0)


def test_a_stop_not_acted_on_is_said_again_while_they_still_walk_toward_it():
    # a wall across the route 4 m ahead; the walker does not stop when told (a word lost to
    # noise) and walks on: the alert comes again, never once and then silence
    def clearance(x, y):
        return max(0.0, abs(y - 4.0) - 0.1) if abs(x) < 2.0 else 2.0

    g, _ = start(heading=0.0, clearance=clearance)
    w = Walk(g).run(2.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    w.run(5.0, lambda t: (0.0, min(3.6, 0.8 * max(0.0, t - 1.5))), 0.0)
    stops = [s.t for s in w.says() if s.command == "stop"]
    assert len(stops) >= 2, w.log
    assert stops[1] - stops[0] >= P.halt_time_s + P.halt_settle_s  # not a stream


def test_a_stop_acted_on_is_said_once():
    def clearance(x, y):
        return max(0.0, abs(y - 4.0) - 0.1) if abs(x) < 2.0 else 2.0

    g, _ = start(heading=0.0, clearance=clearance)
    w = Walk(g).run(2.0, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    for _ in range(100):
        if any(s.command == "stop" for s in w.says()):
            break
        w.run(0.05, lambda t: (0.0, 0.8 * max(0.0, t - 1.5)), 0.0)
    y = 0.8 * max(0.0, w.t - 1.5)
    w.run(1.0, lambda t: (0.0, y + 0.3 * min(1.0, t - w.t)), 0.0)  # a short halt
    w.run(3.0, (0.0, y + 0.3), 0.0)
    assert [s.command for s in w.says()].count("stop") == 1, w.log


def _box(half_width_m: float, far_wall_y_m: float):
    """Clearance inside a box from y = -0.8 to ``far_wall_y_m``, ``half_width_m`` either side of x = 0."""

    def clearance(x, y):
        return max(0.0, min(half_width_m - abs(x), far_wall_y_m - y, y + 0.8))

    return clearance


def test_a_standing_user_facing_the_only_way_is_sent_off_on_a_relaxed_walk_not_turned_round():
    # a dead-end box 1.6 m wide, facing the route's way: no heading within the search is clear
    # for the full walk off, so turning away and back cannot find one either; the walk off is
    # relaxed at once (the look-ahead still guards the walk) instead of after two wasted turns
    _, out = start(heading=0.0, clearance=_box(0.8, 2.4))
    assert says(out) == ["go_straight"]
    # with less room than even the most relaxed walk off, nobody is sent into the wall
    _, out = start(heading=0.0, clearance=_box(0.8, 1.2))
    assert "go_straight" not in says(out)


@pytest.mark.parametrize("feet", [None, "standing"])
def test_arrival_counts_the_walk_on_of_someone_whose_walk_is_still_within_the_fixes_scatter(feet):
    # walking at 0.8 m/s past the goal 0.5 m to its side, with fixes whose error estimate
    # (0.4 m) hides the walk from the "walking" test: the arrival is said before they enter the
    # radius, where walking on for its airtime and their reaction stops them inside it, not
    # once they are inside and then walk through it and out. Also when the helmet's IMU still
    # says "standing" (it sees a set-off late): only the alert takes its word
    route = Route(t=0.0, goal="d", waypoints=((0.0, 0.0), (0.0, 4.0)), length_m=4.0)
    g, _ = start(route=route, heading=0.0, pos=(0.5, 0.0))
    said_at = None
    t = 0.0
    while t < 7.0 and said_at is None:
        t = round(t + 0.05, 6)
        y = 0.8 * max(0.0, t - 1.0)
        outs = g.on_heading(t, 0.0, feet=feet)
        if round(t * 20) % 2 == 0:
            outs += g.on_fix(fix(t, 0.5, y, error_m=0.4))
            outs += g.tick(t)
            assert not g.context.motion.walking or said_at is not None
        if "arrived" in says(outs):
            said_at = y
    assert said_at is not None
    assert math.hypot(0.5, 4.0 - said_at) > P.arrival_radius_m


def _stand_facing_a_wall_with_scattering_fixes(feet):
    """A standing wearer 1 m from a wall, facing it; the fixes (0.15 m error) drift toward it."""
    g, _ = start(heading=0.0, clearance=_box(1.0, 1.0))
    outs = []
    for i in range(1, 41):
        t = round(0.05 * i, 6)
        outs += g.on_heading(t, 0.0, feet=feet)
        if i % 2 == 0:
            y = 0.02 * (i % 20)  # 0.35 m toward the wall within a second, then back
            outs += g.on_fix(fix(t, 0.0, y, error_m=0.15))
            outs += g.tick(t)
    return says(outs)


def test_a_standing_wearer_whose_fixes_scatter_hears_no_alert_when_the_imu_feels_no_steps():
    assert "stop" in _stand_facing_a_wall_with_scattering_fixes(None)  # may be a walk: alert
    assert "stop" not in _stand_facing_a_wall_with_scattering_fixes("standing")
    assert "stop" in _stand_facing_a_wall_with_scattering_fixes("walking")
