"""One set of trip rules for the batch (simulate, demo) and the live sim backend (uwbnav run)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from uwbnav.planning import PlanningParams, RoutePlanner, load_map
from uwbnav.records import Say
from uwbnav.sim.sources import SimSession
from uwbnav.sim.trial import STEP_S, TrialSpec, bundled_map, room_occupancy, run_trial
from uwbnav.sim.trip import (
    ARRIVAL_SLACK_M,
    MIN_TRIP_M,
    SETTLE_S,
    START_CLEARANCE_M,
    Trip,
    optimal_walk,
    sample_trip,
    trip_timeout_s,
)
from uwbnav.sim.world import make_rngs

LAB = str(bundled_map("lab"))


def _world(collision=None, done=False, walked_m=0.0, off_m=0.0):
    walker = SimpleNamespace(done=done, walked_m=walked_m)
    return SimpleNamespace(collision=collision, walker=walker, true_distance_to=lambda x, y: off_m)


def test_a_trip_ends_by_collision_arrival_no_route_or_timeout():
    dest = SimpleNamespace(name="door", x_m=1.0, y_m=1.0)
    trip = Trip(dest, optimal_m=5.0, arrival_radius_m=1.0)
    assert trip.limit_s == trip_timeout_s(5.0) == 45.0 + 6.0 * 5.0
    assert trip.ended(0.0, _world(collision=object())) == "collision"  # at any time
    assert trip.ended(100.0, _world()) is None  # nothing else counts before the start
    trip.start(10.0, _world(walked_m=1.5))
    assert trip.walked_m(_world(walked_m=4.0)) == 2.5 and trip.elapsed_s(12.0) == 2.0
    assert trip.ended(10.0 + trip.limit_s, _world()) is None
    assert trip.ended(10.0 + trip.limit_s + 0.01, _world()) == "timeout"
    assert trip.ended(11.0, _world(), no_route=True) == "no_route"
    assert trip.ended(11.0, _world(done=True, off_m=1.0 + ARRIVAL_SLACK_M)) == "arrived"
    assert trip.arrival_error_m == 1.0 + ARRIVAL_SLACK_M
    assert trip.ended(11.0, _world(done=True, off_m=1.0 + ARRIVAL_SLACK_M + 0.01)) == "arrived_far"


@pytest.mark.parametrize("seed", range(6))
def test_starts_have_room_to_stand_and_a_reachable_destination_far_enough(seed):
    navmap = load_map(LAB)
    occ = room_occupancy(navmap, LAB)
    body = PlanningParams().body_radius_m
    optimal = optimal_walk(RoutePlanner(navmap), 1.0)
    (x, y), dest, length = sample_trip(make_rngs(seed)[0], occ, occ, navmap, optimal, body)
    assert occ.clearance_m(x, y, 2.0) >= body + START_CLEARANCE_M
    assert math.hypot(dest.x_m - x, dest.y_m - y) >= MIN_TRIP_M
    assert length == optimal((x, y), (dest.x_m, dest.y_m)) > 0


@pytest.mark.parametrize("seed", [0, 3])
def test_the_live_sim_starts_where_a_batch_trip_of_its_seed_starts(seed):
    batch = run_trial(TrialSpec(seed, LAB), timeout_s=0.5)  # only its start matters here
    live = SimSession(load_map(LAB), seed=seed, speed=50.0, pause_s=0.0)
    w = live.world.walker
    assert (w.x_m, w.y_m, w.bearing_deg) == (*batch.start_xy, batch.track[0][3])
    dest, optimal_m = live._first
    assert (dest.name, optimal_m) == (batch.destination, batch.optimal_m)
    assert live._next_trip_t == pytest.approx(live.world.t + SETTLE_S)  # settles as long, too


def test_a_batch_trip_times_out_by_the_rule():
    r = run_trial(TrialSpec(16, LAB))  # a trip of the default person that does not arrive in time
    assert r.outcome == "timeout"
    assert trip_timeout_s(r.optimal_m) < r.time_s <= trip_timeout_s(r.optimal_m) + STEP_S + 1e-9


def test_a_live_trip_nobody_guides_is_cancelled_at_the_same_timeout():
    s = SimSession(load_map(LAB), seed=4, speed=50.0, pause_s=0.0)
    s.queue("buttons")  # the buttons source is reading
    while s._trip is None or s._trip.started_t is None:
        s.step()
        while not s.queues["buttons"].empty():
            b = s.queues["buttons"].get_nowait()
            if b.button == "select":  # the daemon names the wanted destination: the person starts
                d = s._trip.destination
                s.hear(Say(s.clock.now, "destination", f"{d.spoken.get('en', d.name)}."))
    trip = s._trip
    assert trip.limit_s == trip_timeout_s(trip.optimal_m)
    while s.trips_done == 0:  # nobody says a word: the person stands until the timeout
        s.step()
    assert s.outcomes == ["timeout"]
    t_end = s.clock.now
    assert trip.limit_s < t_end - trip.started_t <= trip.limit_s + 0.05
    assert s.queues["buttons"].get_nowait().button == "cancel"  # then the person cancels it
