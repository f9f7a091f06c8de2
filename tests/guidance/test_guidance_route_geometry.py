"""Route polyline queries: distance, progress (the one rule guidance uses), bends."""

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


def test_legs_and_bends():
    g = RouteGeometry(L_ROUTE)
    assert g.leg_bearing(1) == pytest.approx(0.0) and g.leg_bearing(2) == pytest.approx(90.0)
    assert g.bend_at(1, 1.0) == pytest.approx(90.0)  # north then east: a right turn
    assert g.bend_at(0, 1.0) == 0.0 and g.bend_at(2, 1.0) == 0.0
    assert RouteGeometry([(0, 0), (0, 4), (-3, 4)]).bend_at(1, 1.0) == pytest.approx(-90.0)


def test_progress_by_radius_and_by_passing():
    g = RouteGeometry(L_ROUTE)

    def k(p, s_from=0.0):
        return g.progress(p, s_from, 3.0, 0.5)[2]

    assert k((0.0, 1.0)) == 1
    assert k((0.0, 3.6)) == 2  # inside the pass radius
    assert k((-0.8, 4.3), 3.0) == 2  # past the corner along the first leg
    assert k((2.9, 4.0), 6.0) == 2  # never past the goal
    assert g.progress((0.0, 0.0), 5.0, 3.0, 0.5) == (5.0, 0.0, 2)  # never backwards
    assert RouteGeometry([(1, 1)]).progress((0, 0), 0.0, 3.0, 0.5) == (0.0, 0.0, 0)


def test_progress_is_arc_length_with_the_side_and_stays_on_its_leg_of_a_folded_route():
    s, xt, k = RouteGeometry(L_ROUTE).progress((0.3, 2.0), 0.0, 3.0, 0.5)
    assert (s, k) == (pytest.approx(2.0), 1) and xt == pytest.approx(0.3)  # right of the way north
    # A U-turn round a table: the far leg is nearer, but a walker does not jump across to it.
    u = RouteGeometry([(0.0, 0.0), (0.0, 4.0), (1.0, 4.0), (1.0, 0.0)])
    s, xt, k = u.progress((0.7, 1.0), 1.0, 3.0, 0.5)
    assert (s, k) == (pytest.approx(1.0), 1) and xt == pytest.approx(0.7)


def test_progress_along_a_planned_route():
    import numpy as np

    from uwbnav.planning import NavMap, PlanningParams, RoutePlanner

    g = np.zeros((40, 40), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    g[15:40, 20] = True  # a wall from the top with a 1.4 m gap at the bottom
    r = RoutePlanner(NavMap(g, 0.1), params=PlanningParams(wall_cost=0.0, safety_margin_m=0.0)).plan(
        (0.6, 3.4), (3.4, 3.4)
    )
    geom = RouteGeometry(r.waypoints_xy)
    assert geom.last_index >= 2
    s, _, k = geom.progress((0.6, 3.4), 0.0, 3.0, 0.35)
    assert k == 1 and geom.remaining_m((0.6, 3.4), k) == pytest.approx(r.length_m, rel=1e-6)
    s, _, k = geom.progress(geom.points[1], s, 3.0, 0.35)  # standing on waypoint 1: the next leg
    assert k >= 2
    assert geom.progress((0.6, 3.4), s, 3.0, 0.35)[2] >= k  # and never back
    end = geom.progress((3.35, 3.4), geom.length_m - 0.5, 3.0, 0.35)
    assert end[2] == geom.last_index and geom.distance_to((3.35, 3.4), end[2]) < 0.1


def test_remaining():
    g = RouteGeometry(L_ROUTE)
    assert g.remaining_m((0.0, 1.0), 1) == pytest.approx(6.0)
    assert g.remaining_m((1.0, 4.0), 2) == pytest.approx(2.0)
