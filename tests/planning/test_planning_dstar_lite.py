"""D* Lite against an independent Dijkstra after random cell changes and start moves."""

from __future__ import annotations

import gc
import itertools
import math
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uwbnav.errors import MapError
from uwbnav.planning import DStarLite, OccupancyGrid, dstar_lite
from uwbnav.planning import reference as ref
from uwbnav.planning.astar import AStar


def _check(p: DStarLite, blocked: np.ndarray, start, goal, cost) -> None:
    path = p.plan()
    best = ref.cost_to_goal(blocked, goal, cost).get(start, math.inf)
    if math.isinf(best):
        assert path == []
        return
    assert path[0] == start and path[-1] == goal
    for a, b in itertools.pairwise(path):
        # Every step legal: free cells, neighbours, no corner cutting.
        assert ref.step_allowed(blocked, a, b), (a, b)
    got = ref.path_cost(blocked, path, cost)
    # Steps cost 2**20 and round(√2 · 2**20) internally: 3e-7 relative at most.
    assert got == pytest.approx(best, rel=1e-6, abs=1e-9)
    assert p.cost_to_goal() == pytest.approx(best, rel=1e-6)


@st.composite
def scenarios(draw):
    rows = draw(st.integers(2, 12))
    cols = draw(st.integers(2, 12))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    blocked = rng.random((rows, cols)) < density
    weighted = draw(st.booleans())
    cost = 1.0 + np.round(rng.random((rows, cols)) * 12) / 4 if weighted else None
    cells = st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1))
    start, goal = draw(cells), draw(cells)
    ops = draw(
        st.lists(
            st.one_of(
                st.tuples(st.just("cells"), st.dictionaries(cells, st.booleans(), min_size=1, max_size=6)),
                st.tuples(st.just("move"), cells),
                st.tuples(
                    st.just("cost"), st.dictionaries(cells, st.integers(4, 16), min_size=1, max_size=4)
                ),
            ),
            max_size=8,
        )
    )
    return blocked, cost, start, goal, ops, draw(st.booleans())


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_planning_dstar_matches_dijkstra_after_any_changes(case):
    _run_case(case)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_planning_dstar_matches_dijkstra_with_array_storage(case):
    # Big grids keep g/rhs/weights in array('d') and flags in bytearray: same search, other containers.
    with mock.patch.object(dstar_lite, "LIST_MAX_CELLS", 0):
        _run_case(case)


def _run_case(case) -> None:
    blocked, cost, start, goal, ops, seed = case
    blocked = blocked.copy()
    p = DStarLite(OccupancyGrid.from_array(blocked), start, goal, cost=cost, seed=seed)
    _check(p, blocked, start, goal, cost)
    for kind, arg in ops:
        if kind == "cells":
            p.update_cells(arg)
            for c, v in arg.items():
                blocked[c] = v
        elif kind == "move":
            start = arg
            p.move_start(start)
        else:
            if cost is None:
                continue
            changes = {c: (bool(blocked[c]), q / 4) for c, q in arg.items()}
            p.update_costs(changes)
            for c, q in arg.items():
                cost[c] = q / 4
        _check(p, blocked, start, goal, cost)


def test_planning_dstar_contract_example():
    arr = np.zeros((10, 10), dtype=int)
    arr[5, 0:9] = 1
    grid = OccupancyGrid.from_array(arr, resolution=0.1)
    p = DStarLite(grid, start=(0, 0), goal=(9, 0))
    path = p.plan()
    assert path[0] == (0, 0) and path[-1] == (9, 0)
    assert all(arr[c] == 0 for c in path)
    assert p.stats["expanded"] >= 0
    p.update_cells({(5, 9): True})  # the gap closes
    assert p.plan() == []
    p.update_cells({(5, 9): False})
    p.move_start((1, 1))
    assert p.plan()[0] == (1, 1)


def test_planning_dstar_pure_costs_are_one_and_root_two():
    p = DStarLite(OccupancyGrid.from_array(np.zeros((4, 6))), (0, 0), (3, 5), seed=False)
    path = p.plan()
    assert p.path_cost(path) == pytest.approx(2 + 3 * math.sqrt(2), rel=1e-6)
    assert len(path) == 6


def test_planning_dstar_no_corner_cutting():
    arr = np.array([[0, 1], [1, 0]])
    p = DStarLite(OccupancyGrid.from_array(arr), (0, 0), (1, 1))
    assert p.plan() == []


def test_planning_dstar_blocked_start_or_goal_is_unreachable():
    arr = np.zeros((5, 5))
    arr[2, 2] = 1
    assert DStarLite(OccupancyGrid.from_array(arr), (2, 2), (4, 4)).plan() == []
    assert DStarLite(OccupancyGrid.from_array(arr), (0, 0), (2, 2)).plan() == []


def test_planning_dstar_goal_freed_later_becomes_reachable():
    arr = np.zeros((5, 5))
    arr[4, 4] = 1
    p = DStarLite(OccupancyGrid.from_array(arr), (0, 0), (4, 4), seed=False)
    assert p.plan() == []
    p.update_cells({(4, 4): False})
    assert p.plan()[-1] == (4, 4)


def test_planning_dstar_cells_off_the_grid_are_refused():
    p = DStarLite(OccupancyGrid.from_array(np.zeros((3, 3))), (0, 0), (2, 2))
    with pytest.raises(MapError, match="outside"):
        p.update_cells({(3, 0): True})
    with pytest.raises(MapError, match="start"):
        DStarLite(OccupancyGrid.from_array(np.zeros((3, 3))), (-1, 0), (2, 2))


def test_planning_dstar_replan_is_local_on_a_big_grid():
    # A seeded 300 x 300 grid: a 3 x 3 block on the path is repaired with few expansions.
    arr = np.zeros((300, 300), dtype=bool)
    arr[100:200, 150] = True
    p = DStarLite(OccupancyGrid.from_array(arr), (10, 10), (290, 290))
    path = p.plan()
    assert p.stats["seeded"]
    r, c = path[40]
    p.move_start(path[30])
    p.update_cells({(r + dr, c + dc): True for dr in (-1, 0, 1) for dc in (-1, 0, 1)})
    new = p.plan()
    assert p.stats["last_expanded"] < 2000
    blocked = arr.copy()
    blocked[r - 1 : r + 2, c - 1 : c + 2] = True
    assert ref.path_cost(blocked, new) == pytest.approx(
        ref.path_cost(blocked, AStar(blocked).plan(path[30], (290, 290))), rel=1e-6
    )


def _rooms(size: int, seed: int) -> np.ndarray:
    """A floor of rooms with doors, so changes cast long shadows with many tied paths."""
    rng = np.random.default_rng(seed)
    arr = np.zeros((size, size), dtype=bool)
    for k in range(12, size - 4, 12):
        arr[k, :] = True
        arr[:, k] = True
    for k in range(12, size - 4, 12):
        for d in range(0, size, 12):
            arr[k, min(size - 1, d + int(rng.integers(2, 9)))] = False
            arr[min(size - 1, d + int(rng.integers(2, 9))), k] = False
    return arr


@pytest.mark.parametrize("storage_max", [dstar_lite.LIST_MAX_CELLS, 0])
@pytest.mark.parametrize("seed", [0, 2])
def test_planning_dstar_chain_of_changes_on_a_seeded_floor(storage_max, seed):
    # The bench's walk: a block moves onto the route, a box appears ahead, the walker drifts,
    # the block moves back; exact after each step, with leftover queue entries in play.
    rng = np.random.default_rng(seed)
    arr = _rooms(90, seed)
    start, goal = (2, 2), (87, 87)
    with mock.patch.object(dstar_lite, "LIST_MAX_CELLS", storage_max):
        p = DStarLite(OccupancyGrid.from_array(arr), start, goal, seed=True)
        blocked = arr.copy()
        _check(p, blocked, start, goal, None)
        for _ in range(6):
            path = p.plan()
            if len(path) < 12:
                break
            start = path[len(path) // 4]
            p.move_start(start)
            _check(p, blocked, start, goal, None)
            r, c = path[len(path) // 4 + 8]
            block = {
                (r + dr, c + dc): True
                for dr in range(-2, 3)
                for dc in range(-2, 3)
                if 0 <= r + dr < 90 and 0 <= c + dc < 90 and (r + dr, c + dc) not in (start, goal)
            }
            freed = {cell: False for cell in map(tuple, np.argwhere(blocked & ~arr)) if rng.random() < 0.5}
            changes = {**freed, **block}
            p.update_cells(changes)
            for cell, v in changes.items():
                blocked[cell] = v
            _check(p, blocked, start, goal, None)
            drift = (min(89, start[0] + 5), max(0, start[1] - 5))
            if not blocked[drift]:
                start = drift
                p.move_start(start)
                _check(p, blocked, start, goal, None)


def test_planning_dstar_big_grid_state_is_not_walked_by_the_gc():
    # A full collection walked the lists of a 1000 x 1000 floor in 33 ms, in the middle of replans.
    p = DStarLite(OccupancyGrid.from_array(np.zeros((400, 400))), (0, 0), (399, 399))
    assert len(p.plan()) == 400
    for state in (p._g, p._rhs, p._q, p._blocked, p._dirty):
        assert len(gc.get_referents(state)) <= 1  # at most its type, never its 160 000 cells
