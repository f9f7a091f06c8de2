"""Route polyline queries: distance, progress, waypoint advance, turns."""

from __future__ import annotations

import pytest

from uwbnav.guidance import RouteGeometry, project_to_segment

L_ROUTE = ((0.0, 0.0), (0.0, 4.0), (3.0, 4.0))


def test_lengths_and_duplicates():
    g = RouteGeometry([(0, 0), (0, 0), (0, 4), (3, 4), (3, 4)])
    assert g.points == L_ROUTE
    assert g.cum_m == (0.0, 4.0, 7.0)
    assert g.goal == (3.0, 4.0)


def test_bad_routes():
    with pytest.raises(ValueError, match="at least one"):
        RouteGeometry([])
    with pytest.raises(ValueError, match="not finite"):
        RouteGeometry([(0, 0), (float("nan"), 1)])


def test_projection():
    assert project_to_segment((1.0, 2.0), (0.0, 0.0), (0.0, 4.0)) == (0.5, 1.0)
    u, d = project_to_segment((0.0, 5.0), (0.0, 0.0), (0.0, 4.0))
    assert u == pytest.approx(1.25) and d == pytest.approx(1.0)
    assert project_to_segment((3.0, 4.0), (0.0, 0.0), (0.0, 0.0)) == (0.0, 5.0)


def test_distance_to_path():
    g = RouteGeometry(L_ROUTE)
    assert g.distance_to_path((0.5, 2.0)) == pytest.approx(0.5)
    assert g.distance_to_path((1.5, 5.0)) == pytest.approx(1.0)
    assert RouteGeometry([(1, 1)]).distance_to_path((1, 2)) == pytest.approx(1.0)


def test_turns_and_bearings():
    g = RouteGeometry(L_ROUTE)
    assert g.leg_bearing(1) == pytest.approx(0.0)
    assert g.turn_at(1) == pytest.approx(90.0)  # north then east: a right turn
    assert g.turn_at(0) == 0.0 and g.turn_at(2) == 0.0
    assert RouteGeometry([(0, 0), (0, 4), (-3, 4)]).turn_at(1) == pytest.approx(-90.0)
    assert g.bearing_to((0.0, 0.0), 2) == pytest.approx(36.87, abs=0.01)


def test_advance_by_radius_and_by_passing():
    g = RouteGeometry(L_ROUTE)
    assert g.advance((0.0, 1.0), 1, 0.5) == 1
    assert g.advance((0.0, 3.6), 1, 0.5) == 2  # inside the pass radius
    assert g.advance((-0.8, 4.3), 1, 0.5) == 2  # past the corner along the first leg
    assert g.advance((2.9, 4.0), 2, 0.5) == 2  # never past the goal
    assert g.advance((0.0, 0.0), 2, 0.5) == 2  # never backwards
    assert RouteGeometry([(1, 1)]).advance((0, 0), 0, 0.5) == 0


def test_remaining():
    g = RouteGeometry(L_ROUTE)
    assert g.remaining_m((0.0, 1.0), 1) == pytest.approx(6.0)
    assert g.remaining_m((1.0, 4.0), 2) == pytest.approx(2.0)
