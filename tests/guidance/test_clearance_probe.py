"""Ray walks on the map's clearance (guidance/clearance_probe.py)."""

from __future__ import annotations

import math

import pytest

from uwbnav.guidance.clearance_probe import ClearanceProbe, length_along


def wall_north(y_wall: float):
    """Clearance with one wall across the way, ``y_wall`` north of the origin."""
    return lambda x, y: y_wall - y


def test_a_run_stops_where_the_body_would_lose_its_room():
    probe = ClearanceProbe(wall_north(3.0))
    assert probe.run_m((0.0, 0.0), 0.0, 0.5, 10.0) == pytest.approx(2.5, abs=0.06)
    # along the wall nothing comes nearer: the whole walk asked for
    assert probe.run_m((0.0, 0.0), 90.0, 0.5, 4.0) == pytest.approx(4.0)
    # without a map everything is clear
    assert ClearanceProbe().run_m((0.0, 0.0), 0.0, 0.5, 4.0) == 4.0
    assert not ClearanceProbe().known and math.isinf(ClearanceProbe().room_at((0.0, 0.0)))


def test_a_body_already_closer_than_wanted_is_not_blocked_by_where_it_stands():
    probe = ClearanceProbe(wall_north(0.3))
    need = probe.need_m((0.0, 0.0), 0.35)
    assert need < 0.3
    assert probe.run_m((0.0, 0.0), 180.0, need, 2.0) == pytest.approx(2.0)  # away from the wall


def _sector(lo_deg: float, hi_deg: float):
    """Clear only within a sector of bearings from the origin (a doorway seen from before it)."""

    def clearance(x: float, y: float) -> float:
        if math.hypot(x, y) < 0.5:
            return 5.0
        b = math.degrees(math.atan2(x, y)) % 360.0
        return 5.0 if lo_deg <= b <= hi_deg else 0.0

    return clearance


def test_the_centred_way_keeps_a_turns_error_from_the_edges_of_a_wide_sector():
    probe = ClearanceProbe(_sector(42.0, 120.0))
    way = probe.centred_way((0.0, 0.0), 30.0, 0.2, 3.0, spread_deg=0.0, max_off_deg=90.0, margin_deg=15.0)
    assert way == pytest.approx(60.0, abs=0.1)  # the nearest clear bearing (45), moved 15 deg in
    narrow = ClearanceProbe(_sector(62.0, 78.0))
    way = narrow.centred_way((0.0, 0.0), 0.0, 0.2, 3.0, spread_deg=0.0, max_off_deg=90.0, margin_deg=15.0)
    assert way == pytest.approx(70.0, abs=0.1)  # narrower than two margins: its middle


def test_a_walk_may_ask_for_a_different_length_along_each_bearing():
    # a table 1.5 m north, open to the east: the full walk of 3 m only goes east, but a walk
    # that need only reach a point 1 m north is clear straight ahead
    def clearance(x: float, y: float) -> float:
        return 1.5 - y if abs(x) < 1.0 else 5.0

    probe = ClearanceProbe(clearance)
    assert probe.bearing_with_run((0.0, 0.0), 0.0, 0.2, 3.0, spread_deg=0.0, max_off_deg=90.0) != 0.0
    short_north = lambda b: 1.0 if abs(((b + 180.0) % 360.0) - 180.0) < 10.0 else 3.0  # noqa: E731
    assert length_along(short_north, 0.0) == 1.0 and length_along(3.0, 0.0) == 3.0
    assert probe.walk_clear((0.0, 0.0), 0.0, 0.2, short_north)
    assert not probe.walk_clear((0.0, 0.0), 0.0, 0.2, 3.0)
    assert probe.bearing_with_run((0.0, 0.0), 0.0, 0.2, short_north, spread_deg=0.0, max_off_deg=90.0) == 0.0
