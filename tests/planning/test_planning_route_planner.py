"""RoutePlanner: clearance, snapping notes, unreachable reasons, map updates, next waypoint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwbnav.errors import ConfigError, PlanError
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
    # without wall cost the route hugs the wall at the lethal radius (0.35 m: a 0.1 m passage margin)
    flat = PlanningParams(wall_cost=0.0, safety_margin_m=0.0, passage_margin_m=0.1)
    straight = RoutePlanner(nav, params=flat).plan((0.5, 0.45), (7.5, 0.45))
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


def test_planning_move_start_without_route_raises():
    rp = RoutePlanner(NavMap(_room(), 0.1))
    with pytest.raises(PlanError):
        rp.move_start((1.0, 1.0))


def test_planning_params_are_validated():
    with pytest.raises(ConfigError, match=r"planning\.body_radius_m"):
        PlanningParams(body_radius_m=-0.1)


def _two_ways():
    # 8 x 4 m room, a wall across x = 4 with a 0.9 m gap near the bottom (the short way, tight for
    # a 0.25 m body) and a 2 m opening at the top (a detour of ~2 m)
    g = _room(40, 80)
    g[1:39, 39:41] = True
    g[5:14, 39:41] = False  # gap y 0.5..1.4 m
    g[19:39, 39:41] = False  # opening y 1.9..3.9 m
    return NavMap(g, 0.1)


def test_planning_safety_band_prefers_the_roomy_way():
    nav = _two_ways()
    r = RoutePlanner(nav).plan((1.0, 0.9), (7.0, 0.9))
    assert r.reachable
    ys = [y for x, y in r.path_xy if 3.9 <= x <= 4.1]
    assert min(ys) > 1.9, "the route goes through the wide opening"
    # without the band it squeezes through the gap
    tight = RoutePlanner(nav, params=PlanningParams(safety_margin_m=0.0)).plan((1.0, 0.9), (7.0, 0.9))
    assert min(y for x, y in tight.path_xy if 3.9 <= x <= 4.1) < 1.5


def test_planning_safety_band_is_used_where_there_is_no_other_way():
    g = _room(30, 80)
    g[1:29, 39:41] = True
    g[10:19, 39:41] = False  # the only way: a 0.9 m gap
    nav = NavMap(g, 0.1)
    rp = RoutePlanner(nav)
    r = rp.plan((1.0, 1.5), (7.0, 1.5))
    assert r.reachable
    # through the gap along its middle (clearance 0.45 m = body + 0.2)
    mid = [y for x, y in r.path_xy if 3.9 <= x <= 4.1]
    assert all(abs(y - 1.45) <= 0.06 for y in mid)
    assert rp.band[nav.world_to_cell(4.0, 1.45)]


def test_planning_waypoint_chords_keep_out_of_the_safety_band(lab):
    rp = RoutePlanner(lab)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(40):
        start = (float(rng.uniform(0.7, 6.8)), float(rng.uniform(0.7, 6.8)))
        if rp.clearance_at(*start) < 0.6:
            continue
        dest = lab.destinations[int(rng.integers(len(lab.destinations)))]
        r = rp.plan(start, (dest.x_m, dest.y_m))
        if not r.reachable:
            continue
        path_cells = {lab.world_to_cell(x, y) for x, y in r.path_xy}
        for a, b in zip(r.waypoints_xy, r.waypoints_xy[1:], strict=False):
            cells, corners = segment_cells(lab.world_to_cell(*a), lab.world_to_cell(*b))
            assert not any(rp.inflated[c] for c in cells + corners)
            # a chord is in the band only where the path itself is
            assert all(c in path_cells for c in cells if rp.band[c])
        checked += 1
    assert checked >= 10


def test_planning_clearance_at():
    nav = NavMap(_room(20, 20), 0.1)
    rp = RoutePlanner(nav)
    # cell (10, 10) of a 20 x 20 room: 9 cells from the far walls' centres, minus half a cell
    assert rp.clearance_at(1.05, 1.05) == pytest.approx(0.85)
    assert rp.clearance_at(0.05, 1.0) == 0.0  # in the wall
    assert rp.clearance_at(-1.0, 1.0) == 0.0 and rp.clearance_at(float("nan"), 1.0) == 0.0


def test_planning_band_costs_stay_valid_for_dstar_lite(lab):
    rp = RoutePlanner(lab)
    free = ~rp.inflated
    assert (rp.cost[free] >= 1.0).all() and np.isfinite(rp.cost).all()
    p = PlanningParams()
    assert rp.cost[free].max() <= 1.0 + p.wall_cost + p.safety_cost + 1e-9
