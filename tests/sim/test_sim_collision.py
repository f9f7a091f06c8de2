"""The collision test: the true body circle against solid cells."""

from __future__ import annotations

import numpy as np
import pytest

from uwbnav.sim.collision import Occupancy, body_collides, segment_blocked_m


def _room() -> Occupancy:
    arr = np.zeros((50, 50), dtype=bool)
    arr[20:25, 20:30] = True  # a table from (2.0, 2.0) to (3.0, 2.5)
    return Occupancy(arr, 0.1)


def test_free_point_far_from_obstacles_does_not_collide() -> None:
    assert not body_collides(_room(), 1.0, 1.0, 0.25)


@pytest.mark.parametrize(("x", "y"), [(2.5, 1.8), (2.5, 2.7), (1.8, 2.2), (3.2, 2.2), (1.85, 1.85)])
def test_body_touching_the_table_collides(x: float, y: float) -> None:
    assert body_collides(_room(), x, y, 0.25)


def test_collision_distance_is_the_circle_not_the_cell_centre() -> None:
    occ = _room()
    # Table edge at y = 2.0: a 0.25 m body centred 0.26 m below is clear, 0.24 m below touches.
    assert not body_collides(occ, 2.5, 2.0 - 0.26, 0.25)
    assert body_collides(occ, 2.5, 2.0 - 0.24, 0.25)
    # Corner (2.0, 2.0): diagonal distance counts.
    assert not body_collides(occ, 2.0 - 0.18, 2.0 - 0.18, 0.25)  # 0.255 m away
    assert body_collides(occ, 2.0 - 0.17, 2.0 - 0.17, 0.25)  # 0.240 m away


def test_leaving_the_grid_is_a_collision() -> None:
    assert body_collides(_room(), 0.1, 2.0, 0.25)
    assert body_collides(_room(), -1.0, 2.0, 0.25)


def test_line_of_sight_through_the_table_is_measured() -> None:
    occ = _room()
    assert segment_blocked_m(occ, (1.0, 1.0), (1.0, 4.0)) == 0.0
    crossed = segment_blocked_m(occ, (2.5, 1.0), (2.5, 4.0))
    assert crossed == pytest.approx(0.5, abs=0.05)


def test_clearance() -> None:
    occ = _room()
    assert occ.clearance_m(2.5, 1.5) == pytest.approx(0.5, abs=1e-9)
    assert occ.clearance_m(2.5, 2.2) == 0.0


def test_optimal_length_stops_at_the_arrival_circle() -> None:
    from uwbnav.sim.trip import path_length_to_circle

    path = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)]
    assert path_length_to_circle(path, (4.0, 3.0), 1.0) == pytest.approx(6.0)
    assert path_length_to_circle(path, (4.0, 3.0), 0.0) == pytest.approx(7.0)
    assert path_length_to_circle(path, (0.5, 0.0), 1.0) == 0.0
