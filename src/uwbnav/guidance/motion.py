"""What the sensors say about the user's body: where, which way, how fast, standing or not.

Kept across trips (the device is worn all day); the guide asks it questions and never keeps its
own copies. Speeds are the slope of a straight-line fit through the last second of valid fixes
(the distance between two fixes 0.6 s apart read a 0.9 m/s walker as 1.3–1.7 m/s where walls
scatter the fixes, and every stop distance grew with it); the turn rate from the heading, smoothed with a short
time constant; where a standing user stands from the mean of their fixes since they stopped
(:class:`~uwbnav.guidance.stand_point.StandPoint`).
"""

from __future__ import annotations

import math
from collections import deque

from uwbnav.frames import bearing_deg, heading_vector, wrap180, wrap360
from uwbnav.guidance.stand_point import StandPoint

#: heading samples further apart than this do not give a turn rate
RATE_GAP_S = 0.5
#: the turn rate is smoothed with this time constant
RATE_TAU_S = 0.25
#: speed is fitted over this much fix history. A fit through every fix of a second averages
#: their scatter (0.1–0.3 m in a building) that the distance between the ends of a shorter
#: baseline took at face value; measured against the 0.6 s two-fix speed (`uwbnav simulate`,
#: default person): lab 100 trips 67 -> 78 % (s0), 74 -> 78 % (s1), clinic 100 trips 55 -> 63 %
#: with collisions 16 -> 9 (s0) but 40 trips of s1 55 -> 47.5 % (7 -> 8); 1.0 s also beat a fit
#: over 0.8 s in the clinic (40 trips)
SPEED_FIT_S = 1.0
#: a fit needs this many fixes spanning at least :data:`SPEED_MIN_SPAN_S`
SPEED_MIN_FIXES = 3
SPEED_MIN_SPAN_S = 0.3
#: slower than this over the fit: standing (fix noise alone reads 0.1–0.2 m/s)
STANDING_MPS = 0.2
#: faster than this: walking (the slowest walkers do 0.3 m/s; standing fix noise reads 0.1–0.25)
WALKING_MPS = 0.28
#: turning faster than this: the user is turning (head sway stays below)
TURNING_DPS = 15.0
#: the track follows the fixes with a time constant of this per metre of fix error (at most the
#: second); 0.05 m fixes in an open room: 0.1 s, the fixes themselves
TRACK_TAU_PER_M = 2.5
TRACK_TAU_MAX_S = 1.0
#: a standing position needs this many fixes before it replaces the last fix
STAND_MIN_FIXES = 3
#: walking also means having got somewhere: this far over :data:`MOVE_BASELINE_S` (fix noise
#: scatters ~0.1 m, a slow walker covers 0.35 m)
MOVED_M = 0.25
MOVE_BASELINE_S = 1.2
#: ... and more than this many times the fixes' error estimate. With a map their 1σ is the
#: particle cloud's spread, honest (real RMS error ~0.8 of it; docs/positioning.md): a standing
#: wearer's clinic fixes move 0.13 m in 1.2 s at p90, 0.32 m at p99, at a 1σ of 0.13 m. With it
#: (clinic 100 trips s0 + s1, default + stress person; arrivals / collisions of 400): 2.5 gave
#: 198 / 105 (the stress person's collisions 28 -> 39 and 32 -> 39), 3.5 gives 207 / 80; against
#: the old 2.5 x a 1σ 2-3x the error, over ten batches on three maps: 932 / 159 against 939 / 165
SCATTER_SIGMAS = 3.5
#: walking moves the body within this of the way the head faces (people glance aside)
AHEAD_DEG = 70.0
#: the helmet's stand/walk state counts only this close in time to the newest fix (the IMU
#: driver gives it with every heading, 20 a second; older means the IMU went quiet)
FEET_FRESH_S = 0.5


class Motion:
    """The user's measured pose and motion, from valid fixes and map headings."""

    def __init__(self) -> None:
        self.pos: tuple[float, float] | None = None  # the track through the fixes (see on_fix)
        self.raw_pos: tuple[float, float] | None = None  # the last valid fix itself
        self.pos_t: float | None = None  # last valid fix
        self.fix_t: float | None = None  # last fix of any quality
        self.heading: float | None = None
        self.heading_t: float | None = None
        self.rate_dps = 0.0
        self.valid_run = 0
        self.error_m = 0.0
        self._hist: deque[tuple[float, float, float]] = deque()
        self._speed_mps = 0.0
        self._headings: deque[tuple[float, float]] = deque()  # (t, unwrapped bearing) of the last second
        self._stand = StandPoint()
        # the IMU's stand/walk state (positioning/gait.py) and when; None without one
        self.feet: str | None = None
        self.feet_t: float | None = None

    def on_fix(self, t: float, x: float, y: float, error_m: float = 0.0) -> None:
        """A valid fix (``error_m``: its 1σ error estimate).

        :attr:`pos` is not the raw fix but a track through the fixes: carried on along the
        heading at the measured speed, pulled toward each fix with a time constant that grows
        with the fix's error. Where walls between tag and anchors scatter fixes by tens of
        centimetres across a corridor, a walker's own motion is the better guide to where they
        are in the next half second; in an open room (small errors) the track is the fixes.
        """
        self.error_m = error_m if math.isfinite(error_m) else 0.0
        if self.pos is None or self.pos_t is None or not 0.0 < t - self.pos_t <= 1.0:
            track = (x, y)
        else:
            dt = t - self.pos_t
            v = self.speed_mps if self.speed_mps >= WALKING_MPS else 0.0
            px, py = self.pos
            if v > 0.0 and self.heading is not None:
                ux, uy = heading_vector(self.heading)
                px, py = px + ux * v * dt, py + uy * v * dt
            tau = min(TRACK_TAU_MAX_S, TRACK_TAU_PER_M * self.error_m)
            k = 1.0 if tau <= 1e-6 else 1.0 - math.exp(-dt / tau)
            track = (px + k * (x - px), py + k * (y - py))
        self.fix_t = t
        self.raw_pos = (x, y)
        self.pos, self.pos_t = track, t
        self._hist.append((t, x, y))
        while self._hist and t - self._hist[0][0] > MOVE_BASELINE_S:
            self._hist.popleft()
        self._speed_mps = self._fit_speed()
        self.valid_run += 1
        if self.speed_mps < WALKING_MPS:
            self._stand.add(t, x, y)
        else:
            self._stand.reset()

    def on_feet(self, t: float, state: str) -> None:
        """The helmet's stand/walk state at ``t``: ``standing``, ``walking`` or ``unknown``."""
        self.feet, self.feet_t = state, t

    def feet_still(self) -> bool:
        """The IMU says the feet stand, as of the newest fix."""
        if self.feet != "standing" or self.feet_t is None or self.fix_t is None:
            return False
        return abs(self.fix_t - self.feet_t) <= FEET_FRESH_S

    def on_bad_fix(self, t: float) -> None:
        """A fix that must not steer (invalid, or its error too large)."""
        self.fix_t = t
        self.valid_run = 0

    def on_heading(self, t: float, bearing_deg: float) -> None:
        """A map bearing."""
        b = wrap360(bearing_deg)
        if self.heading is not None and self.heading_t is not None:
            dt = t - self.heading_t
            if 0.0 < dt <= RATE_GAP_S:
                inst = wrap180(b - self.heading) / dt
                alpha = 1.0 - math.exp(-dt / RATE_TAU_S)
                self.rate_dps += alpha * (inst - self.rate_dps)
            elif dt > RATE_GAP_S:
                self.rate_dps = 0.0
        unwrapped = b if not self._headings else self._headings[-1][1] + wrap180(b - self._headings[-1][1])
        self._headings.append((t, unwrapped))
        while self._headings and t - self._headings[0][0] > 1.0:
            self._headings.popleft()
        self.heading, self.heading_t = b, t

    def rate_over_dps(self, window_s: float) -> float:
        """Turn rate over the last ``window_s`` of headings (less lag than the smoothed rate)."""
        h = self._headings
        if len(h) < 2:
            return 0.0
        t1, b1 = h[-1]
        i = len(h) - 1
        while i > 0 and t1 - h[i - 1][0] <= window_s:
            i -= 1
        t0, b0 = h[i]
        return (b1 - b0) / (t1 - t0) if t1 - t0 > 1e-6 else 0.0

    @property
    def speed_mps(self) -> float:
        """Speed over the last :data:`SPEED_FIT_S` of valid fixes (0 until there are enough)."""
        return self._speed_mps

    def _fit_speed(self) -> float:
        """The slope of a least-squares line through the recent fixes, x and y against time."""
        h = self._hist
        if len(h) < SPEED_MIN_FIXES:
            return 0.0
        t1 = h[-1][0]
        pts = [q for q in h if t1 - q[0] <= SPEED_FIT_S + 1e-9]
        if len(pts) < SPEED_MIN_FIXES or t1 - pts[0][0] < SPEED_MIN_SPAN_S:
            return 0.0
        n = len(pts)
        mt = sum(q[0] for q in pts) / n
        mx = sum(q[1] for q in pts) / n
        my = sum(q[2] for q in pts) / n
        stt = sum((q[0] - mt) ** 2 for q in pts)
        vx = sum((q[0] - mt) * (q[1] - mx) for q in pts) / stt
        vy = sum((q[0] - mt) * (q[2] - my) for q in pts) / stt
        return min(2.5, math.hypot(vx, vy))

    @property
    def maybe_walking(self) -> bool:
        """The fixes could be a walk (fast enough, got a little way, roughly ahead): for safety,
        which must not wait for a walk to rise above the scatter of bad fixes."""
        if self.speed_mps < WALKING_MPS or len(self._hist) < 2:
            return False
        (_, x0, y0), (_, x1, y1) = self._hist[0], self._hist[-1]
        if math.hypot(x1 - x0, y1 - y0) < MOVED_M:
            return False
        return self.heading is None or abs(wrap180(bearing_deg(x1 - x0, y1 - y0) - self.heading)) <= AHEAD_DEG

    @property
    def may_walk_into_danger(self) -> bool:
        """:attr:`maybe_walking`, for the alert: not while the IMU feels no steps.

        A head that does not bounce with steps is not walking, and in a building the scatter
        of a standing wearer's fixes looks like a walk every few seconds (clinic, 16 trips: 68
        of 232 alerts went to someone standing still, most right after an earlier alert). A
        move beyond the scatter is a walk whatever the IMU says (:attr:`walking`). Only the
        alert takes the IMU's word: the detector sees a set-off 0.6 s late, and arrival (where
        they will stop) and the watch after it must not take a set-off for standing (rearranged
        lab, two trips: "arrived" said at once to someone just setting off, who walked on into
        the furniture beyond the goal).
        """
        if not self.maybe_walking:
            return False
        if not self.feet_still():
            return True
        (_, x0, y0), (_, x1, y1) = self._hist[0], self._hist[-1]
        return self.beyond_scatter((x0, y0), (x1, y1))

    @property
    def walking(self) -> bool:
        """The feet move: fast enough now, and got somewhere over the last second or so.

        Somewhere beyond what the fixes scatter by (a multiple of their error estimate; in a
        building with walls between tag and anchors that is tens of centimetres), and roughly
        the way the head faces: scatter goes any way, walking goes ahead.
        """
        if self.speed_mps < WALKING_MPS or len(self._hist) < 2:
            return False
        (_, x0, y0), (_, x1, y1) = self._hist[0], self._hist[-1]
        if not self.beyond_scatter((x0, y0), (x1, y1)):
            return False
        if self.heading is None:
            return True
        return abs(wrap180(bearing_deg(x1 - x0, y1 - y0) - self.heading)) <= AHEAD_DEG

    def beyond_scatter(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Fixes ``a`` and ``b`` are further apart than the fixes scatter by: a real move."""
        return math.hypot(b[0] - a[0], b[1] - a[1]) >= max(MOVED_M, SCATTER_SIGMAS * self.error_m)

    def turning(self) -> bool:
        """The heading moves."""
        return abs(self.rate_dps) > TURNING_DPS

    @property
    def stand_xy(self) -> tuple[float, float] | None:
        """Where a standing user stands: the mean of their fixes since they stopped."""
        mean = self._stand.xy
        if mean is not None and self._stand.count >= STAND_MIN_FIXES:
            return mean
        return self.pos

    @property
    def stand_span_s(self) -> float:
        """How long the standing fixes behind :attr:`stand_xy` span (0 while walking)."""
        return self._stand.span_s

    def pos_fresh(self, t: float, within_s: float) -> bool:
        """A valid fix in the last ``within_s``."""
        return self.pos_t is not None and t - self.pos_t <= within_s

    def heading_fresh(self, t: float, within_s: float) -> bool:
        """A heading in the last ``within_s``."""
        return self.heading_t is not None and t - self.heading_t <= within_s
