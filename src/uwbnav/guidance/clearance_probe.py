"""Looking ahead on the map's clearance: how far a body can walk along a bearing and keep its room.

Guidance is given the map's clearance as a function ``clearance(x, y)`` = metres from a point to
the nearest obstacle (the planner's distance transform, which follows map reloads). Every
safety rule asks this one question -- how far can a body walk straight along a bearing from
here and keep ``need_m`` of room -- across a small fan of bearings for the heading's own
uncertainty. Without a clearance function everything is clear (pure route following).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from uwbnav.frames import heading_vector, wrap180, wrap360

#: look-ahead sampling along a ray: half a map cell
RAY_STEP_M = 0.05
#: bearings searched either side of the one wanted, in steps of this
SEARCH_STEP_DEG = 5.0

Point = tuple[float, float]
#: a walk's length: metres, or metres as a function of the bearing walked (degrees)
Length = float | Callable[[float], float]


def length_along(length_m: Length, bearing_deg: float) -> float:
    """The walk ``length_m`` asks for along ``bearing_deg``."""
    return length_m(bearing_deg) if callable(length_m) else length_m


class ClearanceProbe:
    """Ray walks on a clearance function (``None``: no map, everything clear)."""

    def __init__(self, clearance: Callable[[float, float], float] | None = None) -> None:
        self.clearance = clearance

    @property
    def known(self) -> bool:
        """True when there is a map to look at."""
        return self.clearance is not None

    def room_at(self, p: Point) -> float:
        """Metres of room at ``p`` (``inf`` without a map)."""
        return math.inf if self.clearance is None else float(self.clearance(p[0], p[1]))

    def run_m(
        self, p: Point, bearing_deg: float, need_m: float, max_m: float, spread_deg: float = 0.0
    ) -> float:
        """How far walking straight along ``bearing_deg`` from ``p`` keeps ``need_m`` of room.

        Checked up to ``max_m`` along the bearing itself and ``spread_deg`` either side of it
        (the heading's uncertainty); the shortest of the rays counts.
        """
        if self.clearance is None or max_m <= 0.0:
            return max(0.0, max_m)
        x, y = p
        run = max_m
        for a in (0.0, -spread_deg, spread_deg) if spread_deg > 0.0 else (0.0,):
            ux, uy = heading_vector(bearing_deg + a)
            d = RAY_STEP_M
            while d <= run + 1e-9:
                if self.clearance(x + ux * d, y + uy * d) < need_m:
                    run = d - RAY_STEP_M
                    break
                d += RAY_STEP_M
        return max(0.0, run)

    def walk_clear(
        self, p: Point, bearing_deg: float, need_m: float, length_m: Length, spread_deg: float = 0.0
    ) -> bool:
        """True when the walk ``length_m`` asks for along ``bearing_deg`` keeps ``need_m`` of room."""
        want = length_along(length_m, bearing_deg)
        return self.run_m(p, bearing_deg, need_m, want, spread_deg) >= want

    def need_m(self, p: Point, want_m: float) -> float:
        """The room to keep from ``p``: ``want_m``, or a little less than ``p`` itself has.

        A body already closer than ``want_m`` to something (a fix next to a table) is not
        'blocked' by that; only walking deeper into it is.
        """
        return min(want_m, self.room_at(p) - 0.03)

    def bearing_with_run(
        self,
        p: Point,
        desired_deg: float,
        need_m: float,
        length_m: Length,
        *,
        spread_deg: float,
        max_off_deg: float,
    ) -> float | None:
        """The bearing nearest ``desired_deg`` whose walk of ``length_m`` stays clear across the spread.

        ``length_m`` may depend on the bearing (a walk toward a goal nearer than the usual
        walk needs only reach it). ``None`` when there is none within ``max_off_deg`` of it.
        """
        if self.clearance is None:
            return wrap360(desired_deg)
        k = 0
        while k * SEARCH_STEP_DEG <= max_off_deg + 1e-9:
            for b in (
                (desired_deg,)
                if k == 0
                else (desired_deg - k * SEARCH_STEP_DEG, desired_deg + k * SEARCH_STEP_DEG)
            ):
                if self.walk_clear(p, b, need_m, length_m, spread_deg):
                    return wrap360(b)
            k += 1
        return None

    def chord_clear(self, a: Point, b: Point, need_m: float) -> bool:
        """True if a body can walk straight from ``a`` to ``b`` keeping ``need_m`` of room."""
        if self.clearance is None:
            return True
        n = max(1, math.ceil(math.dist(a, b) / RAY_STEP_M))
        for i in range(1, n + 1):
            f = i / n
            if self.clearance(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])) < need_m:
                return False
        return True

    def centred_way(
        self,
        p: Point,
        desired_deg: float,
        need_m: float,
        length_m: Length,
        *,
        spread_deg: float,
        max_off_deg: float,
        margin_deg: float,
    ) -> float | None:
        """A clear bearing near ``desired_deg`` with room either side of it for a turn's error.

        Finds the clear bearing nearest ``desired_deg`` (as :meth:`bearing_with_run`), then the
        whole clear sector around it, and moves the bearing inward so it keeps ``margin_deg`` from
        the sector's edges where the sector allows (its middle where it is narrower): a turn that
        ends ±15° off its target then still faces a clear walk. ``None`` when nothing is clear.
        """
        first = self.bearing_with_run(
            p, desired_deg, need_m, length_m, spread_deg=spread_deg, max_off_deg=max_off_deg
        )
        if first is None or self.clearance is None:
            return first

        def ok(b: float) -> bool:
            return self.walk_clear(p, b, need_m, length_m, spread_deg)

        lo = hi = 0.0
        while lo > -180.0 and ok(first + lo - SEARCH_STEP_DEG):
            lo -= SEARCH_STEP_DEG
        while hi < 180.0 and ok(first + hi + SEARCH_STEP_DEG):
            hi += SEARCH_STEP_DEG
        off = wrap180(desired_deg - first)
        m = min(margin_deg, (hi - lo) / 2.0)
        want = min(max(off, lo + m), hi - m)
        return wrap360(first + want)
