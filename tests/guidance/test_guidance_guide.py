"""Guide behaviour, scripted step by step with explicit times (no clock anywhere)."""

from __future__ import annotations

import pytest

from uwbnav.guidance import Catalog, GuidanceParams, Guide, ReplanRequest
from uwbnav.records import Fix, Priority, Route, Say

CAT = Catalog.load()
P = GuidanceParams()
NORTH = Route(t=0.0, goal="door", waypoints=((0.0, 0.0), (0.0, 8.0)), length_m=8.0)
L_ROUTE = Route(t=0.0, goal="desk", waypoints=((0.0, 0.0), (0.0, 4.0), (3.0, 4.0)), length_m=7.0)


def fix(t, x, y, valid=True, error_m=0.1):
    return Fix(t=t, x_m=x, y_m=y, z_m=1.7, method="filter", valid=valid, error_m=error_m)


def says(outs):
    return [o.command for o in outs if isinstance(o, Say)]


def start(route=NORTH, heading=0.0, pos=(0.0, 0.0), lang="en", params=P):
    g = Guide(params, CAT, lang)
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


def test_route_start_orientation_first_then_destination():
    # facing east, route goes north: a standing user is turned on the spot ("rotate", ended by
    # a timed "stop"), never sent off at a guessed angle
    g, out = start(heading=90.0)
    assert says(out) == ["rotate_left", "navigating_to"]
    assert out[0].priority == Priority.TURN
    assert out[1].text == "Going to Door, 8 metres."
    assert g.state == "navigating"


def test_route_start_in_vietnamese():
    _g, out = start(heading=180.0, lang="vi")
    assert [o.text for o in out] == ["Quay phải.", "Đi đến Door, 8 mét."]


def test_unreachable_route_says_so_and_stays_idle():
    g = Guide(P, CAT)
    out = g.set_route(Route(t=0, goal="x", waypoints=(), length_m=0.0, reason="unreachable"), "Door", 0.0)
    assert says(out) == ["no_route"] and g.state == "idle"


def test_walking_straight_is_quiet_except_reassurance():
    g, _ = start()
    w = Walk(g).run(9.0, lambda t: (0.0, 0.4 * t), 0.0)
    cmds = [c for _, c in w.log]
    # 3.6 m in 9 s: no direction change; reassurance once after 10 s is not due yet
    assert "turn_left" not in cmds and "turn_right" not in cmds
    assert cmds.count("go_straight") == 0
    w.run(2.0, lambda t: (0.0, 0.4 * t), 0.0)
    assert [c for _, c in w.log].count("go_straight") == 1  # at 10 s


def test_standing_turn_command_repeats_at_the_interval_only():
    g, _out = start(heading=90.0)  # rotate_left, and the user never reacts
    w = Walk(g).run(16.0, (0.0, 0.0), 90.0)
    times = [t for t, c in w.log if c == "rotate_left"]
    assert times == pytest.approx([5.0, 10.0, 15.0], abs=0.06)
    assert "stop" not in [c for _, c in w.log]  # a turn never begun is not stopped


def test_category_change_needs_dwell():
    g, _ = start()
    w = Walk(g)
    w.run(1.0, (0.0, 0.0), 0.0)
    w.run(0.1, (0.0, 0.0), 60.0)  # a glance right: shorter than dwell_s
    w.run(1.0, (0.0, 0.0), 0.0)
    assert w.log == []
    w.run(1.0, (0.0, 0.0), 60.0)  # turned right for good: target is to the left
    assert [c for _, c in w.log] == ["rotate_left"]
    # held for dwell_s, plus the moment the head-turn rate takes to settle below turning_rate_dps
    # (the 60° jump in one sample reads as a fast turn for ~0.6 s through the rate smoothing)
    assert P.dwell_s - 0.06 <= w.log[0][0] - 2.3 <= P.dwell_s + 0.7


def test_heading_jitter_on_threshold_does_not_chatter():
    g, _ = start()
    jitter = P.hysteresis_deg - 1.0
    w = Walk(g).run(20.0, (0.0, 0.0), lambda t: P.straight_deg + jitter * ((-1) ** round(t * 20)))
    assert [c for _, c in w.log].count("slight_left") == 0
    assert len(w.log) <= 2  # reassurance only


def test_a_nudge_not_carried_out_is_repeated_at_the_interval_only():
    # target 25° to the left of a standing user: a short turn on the spot, whose "stop" is due
    # before the turn can be seen; the user does nothing, so it is repeated at the interval only
    g, out = start(heading=25.0)
    assert says(out)[0] == "rotate_left"
    w = Walk(g).run(12.0, (0.0, 0.0), 25.0)
    times = [t for t, c in w.log if c == "rotate_left"]
    assert times == pytest.approx([5.0, 10.0], abs=0.06)


def test_turning_on_the_spot_ends_with_stop_then_go_straight():
    g, out = start(heading=180.0)  # rotate_right: target behind
    assert says(out)[0] == "rotate_right"
    w = Walk(g)
    # the user rotates right at 60°/s from 180° to 360° where they stand: passing 95° of
    # deviation changes the category to a turn, which must not be said while turning
    w.run(3.0, (0.0, 0.0), lambda t: min(180.0 + 60.0 * t, 360.0))
    cmds = [c for _, c in w.log]
    # turning on the spot, the cue is "stop" (setting off at a guessed angle is what hurts) and
    # it comes early by the reaction time, before the deviation reaches the straight band
    assert cmds == ["stop"]
    t_cue = w.log[0][0]
    assert 180.0 + 60.0 * t_cue < 360.0 - P.straight_deg
    assert w.out[[isinstance(o, Say) for o in w.out].index(True)].priority == Priority.SAFETY
    # standing still and facing the target: sent off straight ahead
    w.run(1.5, (0.0, 0.0), 0.0)
    assert [c for _, c in w.log] == ["stop", "go_straight"]


def test_walking_turn_gets_the_early_go_straight_cue():
    g, _ = start(heading=0.0)
    w = Walk(g).run(1.0, lambda t: (0.0, 0.8 * t), 0.0)  # walking north on the route
    assert w.log == []
    # the user veers right while walking; told to turn left, they turn back at 45°/s
    w.run(1.0, lambda t: (0.0, 0.8 * t), 50.0)
    assert [c for _, c in w.log] == ["turn_left"]
    w.run(2.0, lambda t: (0.0, 0.8 * t), lambda t: max(0.0, 50.0 - 45.0 * (t - 2.0)))
    cue = [(t, c) for t, c in w.log if c != "goal_distance"]
    assert [c for _, c in cue] == ["turn_left", "go_straight"]
    t_cue = cue[1][0]
    assert 50.0 - 45.0 * (t_cue - 2.0) > P.straight_deg  # early: before the heading is right


def test_user_who_stops_short_hears_a_direction_again_soon():
    g, _ = start(heading=90.0)  # rotate_left
    w = Walk(g)
    w.run(1.0, (0.0, 0.0), lambda t: 90.0 - 45.0 * t)  # turns 45° left, stops at 45°
    w.run(3.0, (0.0, 0.0), 45.0)
    assert "stop" in [c for _, c in w.log]  # the turn is ended and measured
    t_rep = [t for t, c in w.log if c == "rotate_left"]
    assert t_rep and t_rep[0] < P.repeat_interval_s  # not the full 5 s


def test_invalid_fixes_never_steer_and_then_position_lost():
    g, _ = start()
    w = Walk(g)
    # invalid fixes that would say "turn" if they were believed
    w.run(0.9, (5.0, 0.0), 0.0, valid=False)
    assert w.log == []
    w.run(0.3, (5.0, 0.0), 0.0, valid=False)
    assert [c for _, c in w.log] == ["position_lost"]
    assert w.out[-1].priority == Priority.SAFETY or any(
        isinstance(o, Say) and o.priority == Priority.SAFETY for o in w.out
    )
    assert g.state == "lost"
    # lost is repeated every lost_repeat_s, nothing else is said
    w.run(11.0, (5.0, 0.0), 0.0, valid=False)
    assert [c for _, c in w.log] == ["position_lost", "position_lost"]


def test_silent_positioner_is_position_lost_and_resume_needs_confirmation():
    g, _ = start(heading=90.0)
    w = Walk(g)
    w.run(1.6, (0.0, 0.0), 90.0, fixes=False)
    assert [c for _, c in w.log] == ["position_lost"]
    w.log.clear()
    # two valid fixes are not enough; the third resumes and the direction is said at once
    w.run(0.2, (0.0, 0.0), 90.0)
    assert w.log == []
    w.run(0.1, (0.0, 0.0), 90.0)
    assert [c for _, c in w.log] == ["position_back", "rotate_left"]
    assert g.state == "navigating"


def test_stale_heading_is_direction_lost():
    g, _ = start()
    t = 0.0
    outs = []
    for i in range(1, 15):  # fixes only, no heading for 1.4 s
        t = i * 0.1
        outs += g.on_fix(fix(t, 0.0, 0.0)) + g.tick(t)
    assert says(outs) == ["heading_lost"]
    out = g.on_heading(t + 0.05, 0.0)
    assert says(out)[0] == "heading_back"


def test_arrival_needs_consecutive_fixes_inside_the_radius():
    g, _ = start(route=Route(t=0, goal="d", waypoints=((0.0, 0.0), (0.0, 3.0)), length_m=3.0))
    outs = []
    for t, y, valid in [(1.0, 2.2, True), (1.1, 2.2, True), (1.2, 1.0, True), (1.3, 2.2, True),
                        (1.4, 2.2, False), (1.5, 2.3, True), (1.6, 2.3, True)]:  # fmt: skip
        # a jump out (1.2) and an invalid fix (1.4) each reset the count
        outs += g.on_heading(t, 0.0) + g.on_fix(fix(t, 0.0, y, valid=valid))
    assert "arrived" not in says(outs)
    g.on_heading(1.7, 0.0)
    out = g.on_fix(fix(1.7, 0.0, 2.4))
    assert says(out) == ["arrived"]
    assert out[0].priority == Priority.ARRIVAL and out[0].text == "Arrived at goal: Door."
    assert g.state == "arrived"
    assert g.on_fix(fix(1.8, 0.0, 2.4)) == [] and g.tick(5.0) == []
    assert g.on_heading(5.0, 180.0) == []


def test_arrival_only_on_the_final_leg():
    # goal (0.5, 0) is right next to the start but the route goes round a wall
    route = Route(t=0, goal="d", waypoints=((0.0, 0.0), (0.0, 3.0), (0.5, 3.0), (0.5, 0.0)), length_m=6.5)
    g, _ = start(route=route, pos=(0.0, 0.2))
    outs = []
    for i in range(1, 8):
        outs += g.on_fix(fix(i * 0.1, 0.0, 0.2))
    assert "arrived" not in says(outs)


def test_sharp_corner_callout_then_stop_then_a_route_from_where_the_user_stands():
    g, _ = start(route=L_ROUTE)
    w = Walk(g)
    w.run(4.4, lambda t: (0.0, min(0.9 * t, 4.0)), 0.0)
    cmds = [c for _, c in w.log]
    assert "turn_ahead_right" in cmds and "stop" in cmds
    assert cmds.index("turn_ahead_right") < cmds.index("stop")
    # "stop" comes one reaction time of walking before the corner, so the user stops at it
    t_stop = next(t for t, c in w.log if c == "stop")
    assert 0.9 * t_stop <= 4.0 - 0.9 * P.predict_s - P.corner_stop_m + 0.1
    # standing at the corner: a new route from there is asked for, and the turn is said standing
    w.run(1.0, (0.0, 4.0), 0.0)
    reqs = [o for o in w.out if isinstance(o, ReplanRequest)]
    assert [r.reason for r in reqs] == ["stopped"] and (reqs[0].x_m, reqs[0].y_m) == (0.0, 4.0)
    assert [c for t, c in w.log if t >= reqs[0].t and c != "goal_distance"] == ["rotate_right"]
    # the new route continues the trip silently: the turn already said stands
    new = Route(t=w.t, goal="desk", waypoints=((0.0, 4.0), (3.0, 4.0)), length_m=3.0, reason="stopped")
    assert says(g.set_route(new, "Door", w.t)) == []


def test_goal_callouts_once_each_when_crossed():
    route = Route(t=0, goal="d", waypoints=((0.0, 0.0), (0.0, 9.0)), length_m=9.0)
    g, _ = start(route=route)
    w = Walk(g).run(12.0, lambda t: (0.0, min(0.8 * t, 9.0)), 0.0)
    got = [(c, o.text) for o in w.out if isinstance(o, Say) and (c := o.command) == "goal_distance"]
    assert [t for _, t in got] == ["Destination in 6 metres.", "Destination in 3 metres."]
    assert g.state == "arrived"


def test_off_route_asks_for_a_replan_once_and_is_quiet_until_a_new_route():
    g, _ = start()
    w = Walk(g).run(4.0, (1.5, 1.0), 0.0)
    reqs = [o for o in w.out if isinstance(o, ReplanRequest)]
    assert len(reqs) == 1 and reqs[0].reason == "off_route"
    assert (reqs[0].x_m, reqs[0].y_m) == (1.5, 1.0)
    assert reqs[0].t == pytest.approx(P.off_route_confirm_s + 0.1, abs=0.11)  # after off_route_confirm_s
    after = [c for t, c in w.log if t >= reqs[0].t]
    assert after == ["off_route"]
    # no route came: ask again after replan_retry_s
    w.run(P.replan_retry_s, (1.5, 1.0), 0.0)
    assert len([o for o in w.out if isinstance(o, ReplanRequest)]) == 2
    # the new route from where the user is: guidance continues at once, no "going to" again
    new = Route(t=w.t, goal="door", waypoints=((1.5, 1.0), (0.0, 8.0)), length_m=7.2, reason="off_route")
    out = g.set_route(new, "Door", w.t)
    # the new route's direction, at once: 12° to the left of a standing user with room ahead is
    # near enough to set off; the correction comes while walking
    assert says(out) == ["go_straight"]
    assert g.state == "navigating"


def test_map_change_route_says_route_changed():
    g, _ = start()
    new = Route(
        t=1.0, goal="door", waypoints=((0.0, 0.0), (1.0, 4.0), (0.0, 8.0)), length_m=8.2, reason="map_change"
    )
    out = g.set_route(new, "Door", 0.5)
    assert says(out) in (["slight_right", "route_changed"], ["go_straight", "route_changed"])


def test_where_am_i_and_repeat_last():
    g, _ = start(heading=90.0)
    (s,) = g.where_am_i(0.5)
    assert s.command == "where_am_i" and s.text == "Door: 8 metres to go, at 9 o'clock."
    (r,) = g.repeat_last(0.6)
    assert r.command == "rotate_left" and r.t == 0.6
    g.clear()
    assert g.state == "idle"
    (r2,) = g.repeat_last(1.0)
    assert r2.command == "rotate_left"  # not navigating: the last thing said, verbatim
    assert [x.command for x in g.where_am_i(1.0)] == ["no_destination"]
    fresh = Guide(P, CAT)
    assert [x.command for x in fresh.repeat_last(0.0)] == ["nothing_to_repeat"]


def test_snapshot_is_json_able():
    import json

    g, _ = start(heading=30.0)
    snap = g.snapshot()
    json.dumps(snap)
    assert snap["state"] == "navigating" and snap["command"] == "rotate_left"
    assert snap["deviation_deg"] == pytest.approx(-30.0)


def test_phrases_for_prerendering():
    g = Guide(P, CAT, "vi")
    texts = dict((t, k) for k, t in g.phrases(["Cửa"]))
    assert texts["Đã đến đích: Cửa."] == "arrived"
    assert texts["Còn 6 mét đến đích."] == "goal_distance"
    assert "Đi thẳng." in texts


def test_fix_with_huge_error_is_degraded():
    g, _ = start()
    outs = []
    for i in range(1, 13):
        outs += g.on_fix(fix(i * 0.1, 3.0, 0.0, error_m=5.0)) + g.on_heading(i * 0.1, 0.0)
    assert says(outs) == ["position_lost"]


def test_obstacle_ahead_says_stop_then_asks_for_a_route_from_there():
    g, _ = start()
    g.set_clearance(lambda x, y: max(0.0, 3.0 - y))  # a wall across the route at y = 3
    # the user walks on at 0.8 m/s until the stop lands (at most 1.5 s after it), then stands
    w = Walk(g).run(3.0, lambda t: (0.0, min(0.8 * t, 1.95)), 0.0)
    stops = [(t, c) for t, c in w.log if c == "stop"]
    assert len(stops) == 1
    t_stop = stops[0][0]
    # said with a slow reaction (1.5 s) of walking to spare before the body would be 10 cm off it
    assert 0.8 * t_stop + 0.8 * 1.5 <= 3.0 - P.body_radius_m - P.safety_buffer_m
    assert next(o for o in w.out if isinstance(o, Say) and o.command == "stop").priority == Priority.SAFETY
    w.run(2.0, (0.0, 2.4), 0.0)  # standing
    reqs = [o for o in w.out if isinstance(o, ReplanRequest)]
    assert [r.reason for r in reqs] == ["stopped"]


def test_near_a_wall_the_direction_asked_for_leans_away_from_it():
    free, near = start()[0], start()[0]
    near.set_clearance(lambda x, y: max(0.0, x + 0.5))  # a wall 0.5 m left of the route
    for g in (free, near):
        Walk(g).run(1.0, lambda t: (0.0, 0.7 * t), 0.0)
    assert free.snapshot()["deviation_deg"] == pytest.approx(0.0, abs=1.0)
    # even carried out 15° to the left, the asked-for heading must not run into the wall
    assert near.snapshot()["deviation_deg"] >= 5.0


def test_drift_beside_the_route_with_the_way_back_blocked_asks_for_a_route_silently():
    g, _ = start()
    # a post at (0.0, 1.5): the straight way back from (0.4, 1.0) to the route ahead passes it
    g.set_clearance(lambda x, y: max(0.0, ((x - 0.0) ** 2 + (y - 1.6) ** 2) ** 0.5 - 0.2))
    w = Walk(g).run(0.5, (0.35, 1.0), 0.0)
    reqs = [o for o in w.out if isinstance(o, ReplanRequest)]
    assert reqs and reqs[0].reason == "drift"
    assert "off_route" not in [c for _, c in w.log]


def test_tight_spot_gets_a_timed_hop_go_then_stop_before_the_user_moves():
    # a round pocket: 1.2 m of clear walk in every direction, short of the 1.6 m a walk-off needs
    # (a brisk 1 m/s for one reaction delay plus the time to see the walk), long enough for a hop
    g = Guide(P, CAT, "en")
    g.set_clearance(lambda x, y: max(0.0, 1.6 - (x * x + y * y) ** 0.5))
    g.on_fix(fix(0.0, 0.0, 0.0))
    g.on_heading(0.0, 0.0)
    out = g.set_route(NORTH, "Door", 0.0)
    assert says(out)[0] == "go_straight"
    w = Walk(g).run(2.0, (0.0, 0.0), 0.0)  # the user has not set off yet
    stops = [t for t, c in w.log if c == "stop"]
    assert stops, w.log
    # the stop is said before the user can even have started (both land a reaction late), at
    # the hop's walking time: 1.2 m less the spread of two reaction delays at 1 m/s
    assert stops[0] == pytest.approx((1.2 - 0.35) / 1.0, abs=0.1)
    assert [c for t, c in w.log if t < stops[0]] == []


def test_no_turn_prompt_between_go_and_the_user_setting_off():
    # facing 15° left of the route: near enough for a standing user to be sent off. Until they
    # set off, a "slight right" would be carried out right after the go, by a guessed amount
    g, out = start(heading=-15.0)
    assert says(out)[0] == "go_straight"
    w = Walk(g).run(1.5, (0.0, 0.0), -15.0)  # reacting late: still standing
    assert w.log == []
    # once walking, the correction comes
    w.run(2.0, lambda t: (-0.26 * (t - 1.5), 0.97 * (t - 1.5)), -15.0)
    assert "slight_right" in [c for _, c in w.log]
