"""The rules of one simulated trip, shared by every runner: batch and demo (:mod:`uwbnav.sim.trial`)
and the live ``sim`` backend of ``uwbnav run`` (:mod:`uwbnav.sim.sources`).

* **The world** a daemon config describes (:func:`world_params`): who walks, the tag's height,
  the body radius (the planner's own ``planning.body_radius_m``: one value for the route's
  clearance, the collision check and the start rule) and the heading offset.
* **The start** (:func:`sample_trip`): a uniformly drawn point with room to stand (the body radius
  plus :data:`START_CLEARANCE_M` clear in the true room and on the daemon's map), facing a
  uniformly drawn way, with a destination at least :data:`MIN_TRIP_M` away that the true room
  lets a walker reach (:func:`pick_destination`). The live backend draws its first trip so, and
  each next destination from where the person then stands by :func:`pick_destination`.
* **The settle**: the person stands still for :data:`SETTLE_S` before the trip is started.
* **The timeout** (:func:`trip_timeout_s`): a fixed allowance plus seconds per metre of the
  optimal walk, counted from the start.
* **The end** (:meth:`Trip.ended`): a collision; "arrived" said, then the true position within
  the arrival radius plus :data:`ARRIVAL_SLACK_M` (else ``arrived_far``); no route; the timeout.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbnav.errors import MapError
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.world import SimWorld, WorldParams

#: Standing still before the trip starts: 2 s gives the filter ~16 ranges (the helmet after
#: the ready beep).
SETTLE_S = 2.0
#: The true position may be this far outside the arrival radius when "arrived" is said: that is
#: the tag's positioning error, not a guidance failure.
ARRIVAL_SLACK_M = 0.3
#: Timeout: a fixed allowance plus seconds per metre of the optimal path (0.4 m/s walker, turns).
TIMEOUT_BASE_S = 45.0
TIMEOUT_PER_M_S = 6.0
#: Starts are drawn with at least this much room around the body (a person stands somewhere sane).
START_CLEARANCE_M = 0.25
#: Destinations closer than this to the start are not a trip.
MIN_TRIP_M = 2.0
#: Start points drawn before the map is declared to have no trip in it.
START_TRIES = 2000

Optimal = Callable[[tuple[float, float], tuple[float, float]], float | None]
OUTCOMES = ("arrived", "arrived_far", "collision", "no_route", "timeout")


def world_params(cfg: Any, person_name: str | None = None) -> WorldParams:
    """The simulated world of a daemon config: its person (or ``person_name``), tag, body, offset."""
    from uwbnav.sim.person import person

    return WorldParams(
        walker=person(person_name if person_name is not None else str(cfg.sim.person)),
        tag_height_m=float(cfg.uwb.tag_height_m) or 1.7,
        body_radius_m=float(cfg.params["planning"].body_radius_m),
        heading_offset_deg=float(cfg.imu.heading_offset_deg),
    )


def trip_timeout_s(optimal_m: float) -> float:
    """How long a trip of an ``optimal_m`` walk may take before it counts as timed out."""
    return TIMEOUT_BASE_S + TIMEOUT_PER_M_S * optimal_m


def path_length_to_circle(path_xy: Any, goal_xy: tuple[float, float], radius_m: float) -> float:
    """Length of a polyline from its start until it first enters the circle around the goal.

    That is what a perfect walker walks before "arrived": the fair optimum for the path ratio.
    """
    pts = [(float(p[0]), float(p[1])) for p in path_xy]
    if not pts:
        return 0.0
    gx, gy = goal_xy
    if math.hypot(pts[0][0] - gx, pts[0][1] - gy) <= radius_m:
        return 0.0
    total = 0.0
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        seg = math.hypot(x1 - x0, y1 - y0)
        if math.hypot(x1 - gx, y1 - gy) <= radius_m and seg > 0:
            # Solve |p0 + s·(p1 − p0) − g| = r for the first s in [0, 1].
            dx, dy = (x1 - x0) / seg, (y1 - y0) / seg
            fx, fy = x0 - gx, y0 - gy
            b = fx * dx + fy * dy
            c = fx * fx + fy * fy - radius_m * radius_m
            s = -b - math.sqrt(max(0.0, b * b - c))
            return total + max(0.0, min(seg, s))
        total += seg
    return total


def optimal_walk(true_planner: Any, arrival_radius_m: float) -> Optimal:
    """``(start, goal) -> metres`` a perfect walker walks in the true room until "arrived" (None: no way)."""

    def optimal(a: tuple[float, float], b: tuple[float, float]) -> float | None:
        res = true_planner.plan(a, b)
        if not res.reachable:
            return None
        return path_length_to_circle(res.path_xy or res.waypoints_xy, b, arrival_radius_m)

    return optimal


def pick_destination(
    rng: np.random.Generator, xy: tuple[float, float], destinations: Sequence[Any], optimal: Optimal
) -> tuple[Any, float] | None:
    """A destination in random order that is at least :data:`MIN_TRIP_M` away and reachable, with its walk."""
    for i in rng.permutation(len(destinations)):
        d = destinations[int(i)]
        if math.hypot(d.x_m - xy[0], d.y_m - xy[1]) < MIN_TRIP_M:
            continue
        length = optimal(xy, (d.x_m, d.y_m))
        if length is not None:
            return d, length
    return None


def sample_trip(
    rng: np.random.Generator,
    world_occ: Occupancy,
    map_occ: Occupancy,
    navmap: Any,
    optimal: Optimal,
    body_radius_m: float,
) -> tuple[tuple[float, float], Any, float]:
    """A random start (free with room to stand in the world and on the map) and destination."""
    x0, x1, y0, y1 = world_occ.extent_m
    dests = list(navmap.destinations)
    if not dests:
        raise MapError(f"{getattr(navmap, 'path', 'map')}: no destinations to walk to")
    need = body_radius_m + START_CLEARANCE_M
    for _ in range(START_TRIES):
        x = float(rng.uniform(x0, x1))
        y = float(rng.uniform(y0, y1))
        if world_occ.clearance_m(x, y, need + 0.1) < need or map_occ.clearance_m(x, y, need + 0.1) < need:
            continue
        got = pick_destination(rng, (x, y), dests, optimal)
        if got is not None:
            return (x, y), got[0], got[1]
    raise MapError(f"could not find a free start with a reachable destination in {START_TRIES} tries")


def start_bearing_deg(rng: np.random.Generator) -> float:
    """Which way the person faces at the start: any way."""
    return float(rng.uniform(0, 360))


@dataclass
class Trip:
    """One trip under way: where to, how far a perfect walk is, and how it ends."""

    destination: Any
    optimal_m: float
    arrival_radius_m: float
    limit_s: float = math.nan
    started_t: float | None = None
    walked_at_start_m: float = 0.0
    arrival_error_m: float | None = None

    def __post_init__(self) -> None:
        if math.isnan(self.limit_s):
            self.limit_s = trip_timeout_s(self.optimal_m)

    def start(self, t: float, world: SimWorld) -> None:
        """The trip starts now (the start button, or ``navigate_to``)."""
        self.started_t = t
        self.walked_at_start_m = world.walker.walked_m

    def walked_m(self, world: SimWorld) -> float:
        """Metres walked since the start."""
        return world.walker.walked_m - self.walked_at_start_m

    def elapsed_s(self, t: float) -> float:
        """Seconds since the start (0 before it)."""
        return t - self.started_t if self.started_t is not None else 0.0

    def ended(self, t: float, world: SimWorld, *, no_route: bool = False) -> str | None:
        """How the trip ended by ``t`` (one of :data:`OUTCOMES`), or None while it goes on.

        A collision ends it at any time; the rest only count once it has started. ``no_route``:
        the daemon found no way to the destination.
        """
        if world.collision is not None:
            return "collision"
        if self.started_t is None:
            return None
        if world.walker.done:
            d = self.destination
            self.arrival_error_m = world.true_distance_to(d.x_m, d.y_m)
            return (
                "arrived"
                if self.arrival_error_m <= self.arrival_radius_m + ARRIVAL_SLACK_M
                else "arrived_far"
            )
        if no_route:
            return "no_route"
        if t - self.started_t > self.limit_s:
            return "timeout"
        return None
