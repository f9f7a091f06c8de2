"""The Navigator core against small stand-ins for its parts (the real parts have their own tests;
the end-to-end behaviour is covered by the simulator tests)."""

from __future__ import annotations

from dataclasses import dataclass, field

from uwbnav.daemon.navigator import Navigator
from uwbnav.guidance import ReplanRequest, StartNavigation
from uwbnav.records import ButtonEvent, Fix, Heading, Priority, Range, Route, Say, Status


@dataclass
class Dest:
    name: str
    x_m: float
    y_m: float
    spoken: dict = field(default_factory=dict)


@dataclass
class Result:
    path_xy: list
    waypoints_xy: list
    length_m: float
    expanded: int = 5
    reachable: bool = True
    note: str = ""


class Positioner:
    """Every range at t gives a fix at (t, 0) -- enough to exercise the wiring."""

    def update(self, rng):
        if not rng.is_plausible:
            return None
        return Fix(rng.t, rng.t, 0.0, 0.0, "filter", (rng.anchor,), 0.0, 0.05, True)


class Planner:
    def __init__(self):
        self.calls = []

    def plan(self, start, goal):
        self.calls.append(("plan", start, goal))
        return Result([start, goal], [start, goal], 5.0)

    def move_start(self, xy):
        self.calls.append(("move_start", xy))
        return Result([xy, (9.0, 9.0)], [xy, (9.0, 9.0)], 4.0)

    def update_map(self, navmap):
        return 3, Result([(1.0, 0.0), (9.0, 8.0)], [(1.0, 0.0), (9.0, 8.0)], 4.5)


class Guide:
    def __init__(self):
        self.ticks = []
        self.routes = []
        self.feet = []
        self.fixes = []

    def set_route(self, route, label, t):
        self.routes.append(route)
        return [Say(t, "navigating_to", f"Going to {label}", Priority.INFO)]

    def clear(self):
        pass

    def on_fix(self, fix):
        self.fixes.append(fix)
        if fix.x_m >= 3.0 and len(self.routes) == 1:
            return [ReplanRequest(fix.t, fix.x_m, fix.y_m, "off_route")]
        return []

    def on_heading(self, t, bearing, feet=None):
        self.feet.append(feet)
        return [Say(t, "turn_left", "Turn left", Priority.TURN)] if bearing > 180 else []

    def tick(self, t):
        self.ticks.append(round(t, 6))
        return []


class Selector:
    def on_button(self, ev, *, navigating):
        if ev.button == "start":
            return [StartNavigation(ev.t, "door")]
        return []


class Catalog:
    def text(self, key, lang, **fields):
        return key


@dataclass
class Map:
    destinations: list


def make():
    return Navigator(
        Map([Dest("door", 9.0, 9.0, {"en": "the door"})]),
        Positioner(),
        Planner(),
        Guide(),
        Selector(),
        catalog=Catalog(),
        heading_offset_deg=90.0,
    )


def test_start_without_fix_waits_then_plans_on_first_valid_fix():
    nav = make()
    out = nav.feed(ButtonEvent(0.5, "start"))
    assert [o.command for o in out if isinstance(o, Say)] == ["waiting_for_position"]
    out = nav.feed(Range(1.0, "A1", 2.0))
    assert any(isinstance(o, Route) and o.reason == "initial" for o in out)
    assert nav.state == "navigating"


def test_heading_offset_is_applied_before_guidance():
    nav = make()
    nav.feed(Range(0.0, "A1", 2.0))
    nav.navigate_to(0.1, "door")
    out = nav.feed(Heading(0.2, 100.0))  # 100 + 90 = 190 > 180 -> the stand-in says turn left
    assert nav.bearing_deg == 190.0
    assert [o.command for o in out if isinstance(o, Say)] == ["turn_left"]


def test_off_route_request_replans_incrementally_from_the_fix():
    nav = make()
    nav.feed(Range(0.0, "A1", 2.0))
    nav.navigate_to(0.1, "door")
    out = nav.feed(Range(3.0, "A1", 2.0))
    routes = [o for o in out if isinstance(o, Route)]
    assert routes and routes[0].reason == "off_route"
    assert ("move_start", (3.0, 0.0)) in nav.planner.calls


def test_clock_grid_depends_on_record_times_not_on_tick_calls():
    a, b = make(), make()
    for nav in (a, b):
        nav.feed(Range(0.0, "A1", 2.0))
        nav.navigate_to(0.05, "door")
    # a: fed with many ticks in between; b: no ticks at all
    for i in range(1, 30):
        t = i * 0.037
        a.tick(t - 0.01)
        a.feed(Range(t, "A1", 2.0))
        b.feed(Range(t, "A1", 2.0))
    a.tick(29 * 0.037)
    b.tick(29 * 0.037)
    assert a.guide.ticks == b.guide.ticks
    assert a.guide.ticks[:3] == [0.1, 0.2, 0.3]


def test_missing_anchor_reported_once_and_recovery():
    nav = make()
    nav.feed(Range(0.0, "A1", 2.0))
    out = nav.tick(5.0)
    lost = [o for o in out if isinstance(o, Status) and o.source == "anchor:A1"]
    assert len(lost) == 1 and lost[0].state == "lost"
    # the caregiver's business: a status for the page and the journal, nothing in the wearer's ears
    assert not [o for o in out if isinstance(o, Say)]
    later = nav.tick(8.0)
    assert not [o for o in later if isinstance(o, Status | Say)]
    back = nav.feed(Range(8.5, "A1", 2.0))
    assert any(isinstance(o, Status) and o.state == "ok" for o in back)


def test_map_reload_replans_and_says_route_changed():
    nav = make()
    nav.feed(Range(0.0, "A1", 2.0))
    nav.navigate_to(0.1, "door")
    out = nav.reload_map(0.5, Map([Dest("door", 9.0, 9.0)]))
    assert any(isinstance(o, Route) and o.reason == "map_change" for o in out)
    assert nav.guide.routes[-1].reason == "map_change"  # the guide says "route changed" itself


def test_bad_ranges_never_reach_guidance():
    nav = make()
    assert nav.feed(Range(0.0, "A1", float("nan"))) == []
    assert nav.last_fix is None


def test_map_reload_with_moved_anchors_rebuilds_positioning():
    from dataclasses import replace

    from uwbnav.anchors import Anchor
    from uwbnav.positioning import Positioner

    old = [Anchor(f"A{i}", x, y, 2.4) for i, (x, y) in enumerate([(0, 0), (7, 0), (7, 7), (0, 7)], 1)]
    new = [replace(a, x_m=a.x_m + 0.5) for a in old]

    @dataclass
    class AMap:
        destinations: list
        anchors: list

    nav = Navigator(
        AMap([Dest("door", 9.0, 9.0)], old),
        Positioner(old, tag_height_m=1.7),
        Planner(),
        Guide(),
        Selector(),
        catalog=Catalog(),
    )
    out = nav.reload_map(1.0, AMap([Dest("door", 9.0, 9.0)], new))
    assert any(isinstance(o, Status) and o.source == "positioning" and o.state == "restarted" for o in out)
    assert [a.x_m for a in nav.positioner.anchors] == [0.5, 7.5, 7.5, 0.5]
    assert nav.positioner.tag_height_m == 1.7
    # the same anchors again: nothing to rebuild
    kept = nav.positioner
    nav.reload_map(2.0, AMap([Dest("door", 9.0, 9.0)], new))
    assert nav.positioner is kept


def test_headings_reach_the_positioner_as_map_bearings():
    """The particle filter walks its particles along the heading: it gets it, offset applied."""

    class HeadingPositioner(Positioner):
        def __init__(self):
            self.headings = []

        def set_heading(self, t, bearing):
            self.headings.append((t, bearing))

    nav = make()
    pos = HeadingPositioner()
    nav.positioner = pos
    nav.feed(Heading(0.2, 300.0))
    assert pos.headings == [(0.2, 30.0)]  # 300 + 90, wrapped
    # a positioner without set_heading (ls/robust stand-ins, fakes) is fine too
    nav.positioner = Positioner()
    nav.feed(Heading(0.3, 10.0))


def test_a_coasting_fix_from_a_heading_reaches_the_guide_and_the_log_like_a_range_fix():
    """No range for a moment: the positioner coasts on the IMU, called with every heading."""

    class CoastingPositioner(Positioner):
        def set_heading(self, t, bearing, lin_acc=None):
            pass

        def coast(self, t):
            return Fix(t, 7.0, 1.0, 0.0, "filter", ("A1",), 0.0, 0.2, True, note="coasting on the IMU")

    nav = make()
    nav.positioner = CoastingPositioner()
    out = nav.feed(Heading(0.4, 10.0))
    fixes = [o for o in out if isinstance(o, Fix)]
    assert [f.note for f in fixes] == ["coasting on the IMU"]
    assert nav.last_fix is fixes[0] and nav.last_valid_fix is fixes[0]
    assert nav.guide.fixes[-1] is fixes[0]


def test_the_snapshot_says_whether_the_helmet_feels_the_wearer_stand_or_walk():
    from uwbnav.positioning.gait import StandWalkDetector

    class GaitPositioner(Positioner):
        def __init__(self):
            self.gait = StandWalkDetector()

        def set_heading(self, t, bearing, lin_acc_mps2=None):
            self.gait.add(t, lin_acc_mps2)

    nav = make()
    nav.positioner = GaitPositioner()
    nav.feed(Heading(0.05, 10.0))
    assert nav.snapshot()["gait"] == "unknown"  # no acceleration in the records
    for i in range(2, 40):  # 2 s of a still head at 20 Hz: sensor noise only
        nav.feed(Heading(0.05 * i, 10.0, lin_acc_mps2=(0.01 * (i % 3), -0.01 * (i % 2), 0.02)))
    assert nav.snapshot()["gait"] == "standing"
    # the guide hears it with every heading (a standing wearer's fix scatter is no walk)
    assert nav.guide.feet[0] == "unknown" and nav.guide.feet[-1] == "standing"
    nav.positioner = Positioner()  # stand-ins without a detector
    assert nav.snapshot()["gait"] is None
    nav.feed(Heading(2.5, 10.0))
    assert nav.guide.feet[-1] is None


def test_what_the_guide_says_after_arrival_still_reaches_the_speaker():
    # the guide's watch after "arrived" (someone walking on toward something) speaks while
    # the navigator is in its "arrived" state, not only while navigating
    nav = make()

    def on_fix(fix):
        if fix.x_m == 2.0:
            return [Say(fix.t, "arrived", "Arrived", Priority.ARRIVAL)]
        if fix.x_m == 4.0:
            return [Say(fix.t, "stop", "Stop.", Priority.SAFETY)]
        return []

    nav.guide.on_fix = on_fix
    nav.feed(Range(1.0, "A1", 2.0))
    nav.navigate_to(1.1, "door")
    nav.feed(Range(2.0, "A1", 2.0))
    assert nav.state == "arrived"
    out = nav.feed(Range(4.0, "A1", 2.0))
    assert [o.command for o in out if isinstance(o, Say)] == ["stop"]
