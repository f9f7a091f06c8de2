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
    g, out = start(heading=90.0)  # facing east, route goes north: turn left
    assert says(out) == ["turn_left", "navigating_to"]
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
    g, _out = start(heading=90.0)  # turn_left, and the user never reacts
    w = Walk(g).run(16.0, (0.0, 0.0), 90.0)
    times = [t for t, c in w.log if c == "turn_left"]
    assert times == pytest.approx([5.0, 10.0, 15.0], abs=0.06)


def test_category_change_needs_dwell():
    g, _ = start()
    w = Walk(g)
    w.run(1.0, (0.0, 0.0), 0.0)
    w.run(0.3, (0.0, 0.0), 40.0)  # a short glance right: shorter than dwell_s
    w.run(1.0, (0.0, 0.0), 0.0)
    assert w.log == []
    w.run(1.0, (0.0, 0.0), 40.0)  # looking right for good: target is to the left
    assert [c for _, c in w.log] == ["turn_left"]
    # held for dwell_s, plus the moment the head-turn rate takes to settle below turning_rate_dps
    assert P.dwell_s - 0.06 <= w.log[0][0] - 2.3 <= P.dwell_s + 0.3


def test_heading_jitter_on_threshold_does_not_chatter():
    g, _ = start()
    w = Walk(g).run(20.0, (0.0, 0.0), lambda t: 15.0 + 6.0 * ((-1) ** round(t * 20)))
    assert [c for _, c in w.log].count("turn_left") == 0
    assert len(w.log) <= 2  # reassurance only


def test_no_prompts_while_turning_then_early_stop_cue():
    g, out = start(heading=180.0)  # rotate_right: target behind
    assert says(out)[0] == "rotate_right"
    w = Walk(g)
    # the user rotates right at 60°/s from 180° to 360°: passing 120° of deviation
    # changes the category to turn_right, which must not be said while turning
    w.run(3.0, (0.0, 0.0), lambda t: min(180.0 + 60.0 * t, 360.0))
    cmds = [c for _, c in w.log]
    assert cmds == ["go_straight"]
    # the stop cue comes before the deviation reaches the straight band (anticipation)
    t_cue = w.log[0][0]
    assert 180.0 + 60.0 * t_cue < 360.0 - (P.straight_deg - P.hysteresis_deg)


def test_user_who_stops_short_hears_the_turn_again_soon():
    g, _ = start(heading=90.0)  # turn_left
    w = Walk(g)
    w.run(1.0, (0.0, 0.0), lambda t: 90.0 - 45.0 * t)  # turns 45° left, stops at 45°
    w.run(3.0, (0.0, 0.0), 45.0)
    t_rep = [t for t, c in w.log if c == "turn_left"]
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
    assert [c for _, c in w.log] == ["position_back", "turn_left"]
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
    assert out[0].priority == Priority.ARRIVAL and out[0].text == "Arrived at Door."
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


def test_waypoint_advance_gives_the_turn_at_once_and_a_callout_before():
    g, _ = start(route=L_ROUTE)
    w = Walk(g)
    w.run(4.4, lambda t: (0.0, min(0.9 * t, 4.0)), 0.0)
    cmds = [c for _, c in w.log]
    assert "turn_ahead_right" in cmds
    assert cmds.index("turn_ahead_right") < cmds.index("turn_right")
    # the turn is said before the corner is reached (one reaction time of walking early)
    t_turn = next(t for t, c in w.log if c == "turn_right")
    assert 0.9 * t_turn < 4.0 - P.pass_radius_m + 0.1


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
    assert reqs[0].t == pytest.approx(2.0 + 0.1, abs=0.11)  # confirmed after off_route_confirm_s
    after = [c for t, c in w.log if t >= reqs[0].t]
    assert after == ["off_route"]
    # no route came: ask again after replan_retry_s
    w.run(P.replan_retry_s, (1.5, 1.0), 0.0)
    assert len([o for o in w.out if isinstance(o, ReplanRequest)]) == 2
    # the new route from where the user is: guidance continues at once, no "going to" again
    new = Route(t=w.t, goal="door", waypoints=((1.5, 1.0), (0.0, 8.0)), length_m=7.2, reason="off_route")
    out = g.set_route(new, "Door", w.t)
    assert says(out) == ["go_straight"]
    assert g.state == "navigating"


def test_map_change_route_says_route_changed():
    g, _ = start()
    new = Route(
        t=1.0, goal="door", waypoints=((0.0, 0.0), (1.0, 4.0), (0.0, 8.0)), length_m=8.2, reason="map_change"
    )
    out = g.set_route(new, "Door", 0.5)
    assert says(out) == ["turn_right", "route_changed"] or says(out) == ["go_straight", "route_changed"]


def test_where_am_i_and_repeat_last():
    g, _ = start(heading=90.0)
    (s,) = g.where_am_i(0.5)
    assert s.command == "where_am_i" and s.text == "Door: 8 metres to go, at 9 o'clock."
    (r,) = g.repeat_last(0.6)
    assert r.command == "turn_left" and r.t == 0.6
    g.clear()
    assert g.state == "idle"
    (r2,) = g.repeat_last(1.0)
    assert r2.command == "turn_left"  # not navigating: the last thing said, verbatim
    assert [x.command for x in g.where_am_i(1.0)] == ["no_destination"]
    fresh = Guide(P, CAT)
    assert [x.command for x in fresh.repeat_last(0.0)] == ["nothing_to_repeat"]


def test_snapshot_is_json_able():
    import json

    g, _ = start(heading=30.0)
    snap = g.snapshot()
    json.dumps(snap)
    assert snap["state"] == "navigating" and snap["command"] == "turn_left"
    assert snap["deviation_deg"] == pytest.approx(-30.0)


def test_phrases_for_prerendering():
    g = Guide(P, CAT, "vi")
    texts = dict((t, k) for k, t in g.phrases(["Cửa"]))
    assert texts["Đã đến Cửa."] == "arrived"
    assert texts["Còn 6 mét đến đích."] == "goal_distance"
    assert "Đi thẳng." in texts


def test_fix_with_huge_error_is_degraded():
    g, _ = start()
    outs = []
    for i in range(1, 13):
        outs += g.on_fix(fix(i * 0.1, 3.0, 0.0, error_m=5.0)) + g.on_heading(i * 0.1, 0.0)
    assert says(outs) == ["position_lost"]
