"""Where the user is relative to a route polyline: distance to it, progress along it, next waypoint.

Pure 2-D geometry in the map frame (metres). Waypoints come from the planner (start first, goal
last); consecutive duplicates are dropped so every segment has a length. Progress is an arc
length ``s`` along the polyline (0 at the start); guidance steers at the point a look-ahead
distance further on (pure pursuit), which corrects a sideways drift as well as a heading error.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from uwbnav.frames import bearing_deg, wrap180

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Projection:
    """The closest point of one segment to a query point."""

    segment: int  # segment i runs from waypoint i to waypoint i + 1
    u: float  # unclamped position along the segment: 0 at its start, 1 at its end
    distance_m: float  # from the query point to the clamped closest point


def project_to_segment(p: Point, a: Point, b: Point) -> tuple[float, float]:
    """(u, distance) of ``p`` against segment a→b; ``u`` is unclamped, the distance uses clamped u."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    L2 = dx * dx + dy * dy
    if L2 == 0.0:
        return 0.0, math.hypot(p[0] - a[0], p[1] - a[1])
    u = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / L2
    uc = min(1.0, max(0.0, u))
    return u, math.hypot(p[0] - (a[0] + uc * dx), p[1] - (a[1] + uc * dy))


class RouteGeometry:
    """A route polyline with cumulative lengths and the queries guidance needs."""

    def __init__(self, waypoints: Sequence[Sequence[float]]) -> None:
        pts: list[Point] = []
        for w in waypoints:
            x, y = float(w[0]), float(w[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"route waypoint {len(pts)} is not finite: {w!r}")
            if not pts or (x, y) != pts[-1]:
                pts.append((x, y))
        if not pts:
            raise ValueError("a route needs at least one waypoint")
        self.points: tuple[Point, ...] = tuple(pts)
        cum = [0.0]
        for a, b in itertools.pairwise(pts):
            cum.append(cum[-1] + math.hypot(b[0] - a[0], b[1] - a[1]))
        self.cum_m: tuple[float, ...] = tuple(cum)

    @property
    def goal(self) -> Point:
        return self.points[-1]

    @property
    def length_m(self) -> float:
        return self.cum_m[-1]

    @property
    def last_index(self) -> int:
        return len(self.points) - 1

    def distance_to_path(self, p: Point) -> float:
        """Shortest distance from ``p`` to the whole polyline (to the goal for a one-point route)."""
        if len(self.points) == 1:
            g = self.points[0]
            return math.hypot(p[0] - g[0], p[1] - g[1])
        return min(project_to_segment(p, a, b)[1] for a, b in itertools.pairwise(self.points))

    def distance_to(self, p: Point, index: int) -> float:
        """Straight-line distance from ``p`` to waypoint ``index``."""
        w = self.points[index]
        return math.hypot(p[0] - w[0], p[1] - w[1])

    def leg_bearing(self, index: int) -> float:
        """Bearing of the leg that ends at waypoint ``index`` (index ≥ 1)."""
        a, b = self.points[index - 1], self.points[index]
        return bearing_deg(b[0] - a[0], b[1] - a[1])

    def locate(self, p: Point, s_from_m: float, window_m: float) -> tuple[float, float]:
        """Arc length and signed cross-track distance of ``p`` on the route near progress ``s_from_m``.

        Only segments reaching into ``[s_from_m − window_m, s_from_m + window_m]`` are searched
        (a walker does not teleport, and a route that folds back past a table must not capture
        them on the far leg). The nearest of those wins, clamped to its ends. Cross-track > 0 =
        the user is to the right of the route's direction.
        """
        pts = self.points
        if len(pts) == 1:
            return 0.0, 0.0
        best = (math.inf, 0.0, 0.0)
        lo, hi = s_from_m - window_m, s_from_m + window_m
        for i, (a, b) in enumerate(itertools.pairwise(pts)):
            if self.cum_m[i + 1] < lo:
                continue
            if self.cum_m[i] > hi:
                break
            u, d = project_to_segment(p, a, b)
            uc = min(1.0, max(0.0, u))
            if d < best[0] - 1e-12:
                seg = self.cum_m[i + 1] - self.cum_m[i]
                dx, dy = b[0] - a[0], b[1] - a[1]
                # right of the direction of travel in a compass frame (x east, y north): cross < 0
                cross = dx * (p[1] - a[1]) - dy * (p[0] - a[0])
                side = -1.0 if cross > 0 else 1.0
                best = (d, self.cum_m[i] + uc * seg, side * d)
        return best[1], best[2]

    def progress(
        self, p: Point, s_from_m: float, window_m: float, pass_radius_m: float
    ) -> tuple[float, float, int]:
        """Progress of a walker at ``p``: ``(s, cross_track, next_index)``; the one rule guidance uses.

        ``s`` is the arc length :meth:`locate` finds near ``s_from_m`` (within ``window_m``), never
        less than ``s_from_m``: progress does not go backwards. The next waypoint is the first
        strictly ahead of ``s``; standing within ``pass_radius_m`` of it counts as having reached
        it, so the leg after it is the one to follow. Never past the goal.
        """
        s, xt = self.locate(p, s_from_m, window_m)
        s = max(s_from_m, s)
        k = self.index_after(s)
        if k < self.last_index and self.distance_to(p, k) <= pass_radius_m:
            s = max(s, self.cum_m[k])  # standing on the waypoint: the next leg is the one to follow
            k = self.index_after(s)
        return s, xt, k

    def point_at(self, s_m: float) -> Point:
        """The point of the polyline at arc length ``s_m`` (clamped to the route)."""
        pts = self.points
        if len(pts) == 1 or s_m <= 0.0:
            return pts[0]
        if s_m >= self.length_m:
            return pts[-1]
        i = bisect.bisect_right(self.cum_m, s_m) - 1
        a, b = pts[i], pts[i + 1]
        seg = self.cum_m[i + 1] - self.cum_m[i]
        f = (s_m - self.cum_m[i]) / seg
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))

    def bend_at(self, index: int, span_m: float) -> float:
        """The turn a walker makes at waypoint ``index``, seen over ``span_m`` either side (> 0 right).

        A grid planner's route steps round cell corners in short zig-zags; what a person turns by
        is the change between the way in (from ``span_m`` before the waypoint) and the way out
        (to ``span_m`` after it), not each 0.1 m leg's angle. 0 at the start and the goal.
        """
        if index <= 0 or index >= self.last_index:
            return 0.0
        s = self.cum_m[index]
        px, py = self.points[index]
        ax, ay = self.point_at(s - span_m)
        bx, by = self.point_at(s + span_m)
        if math.hypot(px - ax, py - ay) < 1e-6 or math.hypot(bx - px, by - py) < 1e-6:
            return 0.0
        return wrap180(bearing_deg(bx - px, by - py) - bearing_deg(px - ax, py - ay))

    def bearing_out(self, index: int, span_m: float) -> float:
        """The way out of waypoint ``index``: the bearing to the route point ``span_m`` after it."""
        px, py = self.points[index]
        bx, by = self.point_at(self.cum_m[index] + span_m)
        if math.hypot(bx - px, by - py) < 1e-6:
            return self.leg_bearing(max(1, index))
        return bearing_deg(bx - px, by - py)

    def index_after(self, s_m: float) -> int:
        """The first waypoint strictly ahead of arc length ``s_m`` (the goal once on the last leg)."""
        if len(self.points) == 1:
            return 0
        return min(self.last_index, max(1, bisect.bisect_right(self.cum_m, s_m + 1e-9)))

    def remaining_m(self, p: Point, index: int) -> float:
        """Distance still to walk: to waypoint ``index`` straight, then along the route."""
        return self.distance_to(p, index) + (self.length_m - self.cum_m[index])
