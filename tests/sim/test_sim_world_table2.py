"""The world in lockstep, seeded determinism, and the Table II reproduction."""

from __future__ import annotations

import numpy as np
import pytest

from uwbnav.anchors import Anchor
from uwbnav.records import Heading, Range, Say
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.table2 import PAPER_TABLE2, average, format_table2, reproduce_table2
from uwbnav.sim.walker import Walker, WalkerParams
from uwbnav.sim.world import SimWorld, WorldParams, make_rngs

ANCHORS = [
    Anchor("A1", 0, 0, 2.4),
    Anchor("A2", 7.5, 0, 2.4),
    Anchor("A3", 7.5, 7.5, 2.4),
    Anchor("A4", 0, 7.5, 2.4),
]


def _room() -> Occupancy:
    arr = np.zeros((75, 75), dtype=bool)
    arr[0, :] = arr[-1, :] = arr[:, 0] = arr[:, -1] = True  # walls
    arr[40:45, 20:40] = True  # a table from (2.0, 4.0) to (4.0, 4.5)
    return Occupancy(arr, 0.1)


def _world(seed: int, x: float = 3.0, y: float = 2.0, bearing: float = 0.0) -> SimWorld:
    r_walk, r_radio, r_imu, _ = make_rngs(seed)
    w = Walker(x, y, bearing, WalkerParams(), r_walk)
    return SimWorld(_room(), ANCHORS, w, WorldParams(), radio_rng=r_radio, imu_rng=r_imu)


def _walk(world: SimWorld, t_end: float) -> list:
    out = []
    t = world.t
    while t < t_end:
        t = round(t + 0.05, 6)
        out.extend(world.advance(t))
    return out


def test_world_emits_ranges_and_headings_in_time_order() -> None:
    world = _world(1)
    recs = _walk(world, 5.0)
    ts = [r.t for r in recs]
    assert ts == sorted(ts)
    n_r = sum(isinstance(r, Range) for r in recs)
    n_h = sum(isinstance(r, Heading) for r in recs)
    assert 30 <= n_r <= 42  # ~8 Hz minus dropouts
    assert 95 <= n_h <= 101  # 20 Hz
    assert {r.anchor for r in recs if isinstance(r, Range)} == {"A1", "A2", "A3", "A4"}


def test_same_seed_same_world_different_seed_different_world() -> None:
    def run(seed: int):
        world = _world(seed)
        world.hear(Say(0.5, "go_straight", "Go straight"))
        recs = _walk(world, 3.0)
        return [r.to_dict() for r in recs], world.walker.xy

    a, b, c = run(7), run(7), run(8)
    assert a == b
    assert a != c


def test_walking_into_the_table_is_detected_as_a_collision() -> None:
    world = _world(2, x=3.0, y=2.0, bearing=0.0)  # facing +y, the table's edge is at y = 4.0
    world.hear(Say(0.0, "go_straight", "Go straight"))
    _walk(world, 15.0)
    assert world.collision is not None
    assert world.collision.y_m == pytest.approx(4.0 - WorldParams().body_radius_m, abs=0.05)


def test_walking_in_free_space_is_not_a_collision() -> None:
    world = _world(3, x=1.0, y=1.0, bearing=90.0)  # along y = 1, clear of the table
    world.hear(Say(0.0, "go_straight", "Go straight"))
    _walk(world, 6.0)
    assert world.collision is None
    assert world.walker.x_m > 2.5


def test_table2_matches_the_papers_magnitude() -> None:
    rows = reproduce_table2(ANCHORS, Occupancy(np.zeros((75, 75), dtype=bool), 0.1), seed=0)
    assert [r.name for r in rows] == [p[0] for p in PAPER_TABLE2]
    # Averaged over seeds the calibrated radio gives the paper's averages (docs/simulation.md);
    # one seed draws its own antenna offsets, so allow a generous band.
    avgs = np.mean(
        [
            average(reproduce_table2(ANCHORS, Occupancy(np.zeros((75, 75), dtype=bool), 0.1), seed=s))
            for s in range(8)
        ],
        axis=0,
    )
    assert 7.0 < avgs[0] < 15.0  # paper 10.9 cm mean
    assert 12.0 < avgs[1] < 26.0  # paper 18.6 cm max
    assert 8.0 < avgs[2] < 16.0  # paper 11.9 cm RMSE
    for r in rows:
        assert r.max_cm >= r.rmse_cm >= r.mean_cm > 0
    text = format_table2(rows)
    assert "P5" in text and "avg" in text
