"""RoutePlanner: clearance, snapping notes, unreachable reasons, map updates, next waypoint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwbnav.errors import ConfigError, PlanError
from uwbnav.frames import bearing_deg
from uwbnav.planning import NavMap, PlanningParams, RoutePlanner, load_map
from uwbnav.planning.inflation import clearance_m
from uwbnav.planning.waypoints import segment_cells


@pytest.fixture
def lab(repo_root):
    return load_map(repo_root / "maps" / "lab" / "lab.yaml")


def _room(rows=40, cols=60):
    g = np.zeros((rows, cols), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    return g


def test_planning_route_keeps_body_radius_clearance(lab):
    rp = RoutePlanner(lab)
    door, window = lab.destination("door"), lab.destination("window")
    r = rp.plan((door.x_m, door.y_m), (window.x_m, window.y_m))
    assert r.reachable and r.note == ""
    assert r.waypoints_xy[0] == (door.x_m, door.y_m) and r.waypoints_xy[-1] == (window.x_m, window.y_m)
    clear = clearance_m(lab.grid, lab.resolution_m)
    for x, y in r.path_xy[1:-1]:
        assert clear[lab.world_to_cell(x, y)] >= 0.25 - 1e-9
    # Waypoint segments never cross the inflation: the straight line keeps the clearance too.
    for a, b in zip(r.waypoints_xy, r.waypoints_xy[1:], strict=False):
        cells, corners = segment_cells(lab.world_to_cell(*a), lab.world_to_cell(*b))
        assert not any(rp.inflated[c] for c in cells + corners)
    assert 3 <= len(r.waypoints_xy) < len(r.path_xy) / 5
    assert r.length_m == pytest.approx(
        sum(math.dist(a, b) for a, b in zip(r.waypoints_xy, r.waypoints_xy[1:], strict=False))
    )


def test_planning_every_lab_destination_reachable_from_every_other(lab):
    rp = RoutePlanner(lab)
    for a in lab.destinations:
        for b in lab.destinations:
            if a is not b:
                r = rp.plan((a.x_m, a.y_m), (b.x_m, b.y_m))
                assert r.reachable and r.note == "", (a.name, b.name, r.note)


def test_planning_wall_cost_prefers_the_middle():
    g = _room(30, 80)
    nav = NavMap(g, 0.1)
    straight = RoutePlanner(nav, params=PlanningParams(wall_cost=0.0)).plan((0.5, 0.45), (7.5, 0.45))
    middle = RoutePlanner(nav).plan((0.5, 0.45), (7.5, 0.45))
    ys = [y for _, y in middle.path_xy[10:-10]]
    assert max(ys) > 0.9  # leaves the wall where there is room
    assert all(abs(y - 0.45) < 1e-9 for _, y in straight.path_xy[1:-1])


def test_planning_start_in_inflation_is_moved_and_said(lab):
    rp = RoutePlanner(lab)
    r = rp.plan((0.15, 2.0), (2.8, 6.6))
    assert r.reachable
    assert r.note.startswith("start was inside the inflation; moved 0.")
    assert "nearest free cell" in r.note
    r = rp.plan((3.0, 2.7), (2.8, 6.6))  # inside table_1
    assert "start was inside an obstacle" in r.note and r.reachable


def test_planning_goal_in_obstacle_far_from_free_is_unreachable():
    g = _room()
    g[5:35, 10:50] = True
    nav = NavMap(g, 0.1)
    r = RoutePlanner(nav).plan((0.4, 0.4), (3.0, 2.0))
    assert not r.reachable and r.path_xy == [] and r.waypoints_xy == []
    assert "goal is inside an obstacle" in r.note and "no free cell is within 1.0 m" in r.note


def test_planning_walled_off_goal_is_unreachable_with_reason():
    g = _room()
    g[:, 30] = True
    r = RoutePlanner(NavMap(g, 0.1)).plan((0.5, 0.5), (5.0, 2.0))
    assert not r.reachable and "cannot be reached" in r.note
    r = RoutePlanner(NavMap(g, 0.1)).plan((0.5, 0.5), (50.0, 2.0))
    assert not r.reachable and "outside the map" in r.note


def test_planning_update_map_hands_only_changed_cells_and_replans():
    g = _room()
    nav = NavMap(g, 0.1)
    rp = RoutePlanner(nav)
    first = rp.plan((0.5, 2.0), (5.5, 2.0))
    assert first.reachable
    g2 = g.copy()
    g2[10:30, 28:32] = True  # a cabinet appears across the straight line
    n, r = rp.update_map(nav.with_grid(g2))
    assert 0 < n < g.size / 3  # the block and the wall-cost field around it
    assert r is not None and r.reachable and r.length_m > first.length_m
    fresh_rp = RoutePlanner(nav.with_grid(g2))
    fresh = fresh_rp.plan((0.5, 2.0), (5.5, 2.0))
    # The incremental repair finds the same optimum as planning on the new map from scratch.
    assert rp.planner.cost_to_goal() == pytest.approx(fresh_rp.planner.cost_to_goal(), rel=1e-9)
    assert r.length_m == pytest.approx(fresh.length_m, rel=1e-6)
    assert rp.update_map(nav.with_grid(g2))[0] == 0


def test_planning_move_start_is_incremental(lab):
    rp = RoutePlanner(lab)
    door, desk = lab.destination("door"), lab.destination("desk")
    first = rp.plan((door.x_m, door.y_m), (desk.x_m, desk.y_m))
    mid = first.path_xy[len(first.path_xy) // 3]
    again = rp.move_start(mid)
    assert again.reachable and again.waypoints_xy[0] == mid
    assert again.expanded < 50


def test_planning_next_waypoint_bearing_and_progress():
    g = _room(40, 40)
    g[15:40, 20] = True  # a wall from the top with a 1.4 m gap at the bottom
    nav = NavMap(g, 0.1)
    rp = RoutePlanner(nav, params=PlanningParams(wall_cost=0.0))
    r = rp.plan((0.6, 3.4), (3.4, 3.4))
    assert len(r.waypoints_xy) >= 3
    info = rp.next_waypoint((0.6, 3.4))
    wx, wy = r.waypoints_xy[1]
    assert info.index == 1 and (info.x_m, info.y_m) == (wx, wy)
    assert info.bearing_deg == pytest.approx(bearing_deg(wx - 0.6, wy - 3.4))
    assert info.remaining_m == pytest.approx(r.length_m, rel=1e-6)
    # Standing on waypoint 1 moves the target on, and never back.
    later = rp.next_waypoint((wx, wy))
    assert later.index >= 2
    assert rp.next_waypoint((0.6, 3.4)).index >= later.index
    end = rp.next_waypoint((3.35, 3.4))
    assert end.is_goal and end.distance_m < 0.1


def test_planning_next_waypoint_without_route_raises():
    rp = RoutePlanner(NavMap(_room(), 0.1))
    with pytest.raises(PlanError):
        rp.next_waypoint((1.0, 1.0))
    with pytest.raises(PlanError):
        rp.move_start((1.0, 1.0))


def test_planning_params_are_validated():
    with pytest.raises(ConfigError, match=r"planning\.body_radius_m"):
        PlanningParams(body_radius_m=-0.1)
