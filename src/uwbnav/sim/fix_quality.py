"""How good the daemon's fixes were on simulated trips: coverage, error of valid fixes, fixes in walls.

Pure: takes :class:`uwbnav.sim.trial.TrialResult` objects (their ``track`` = (t, x, y,
bearing) truth, ``fixes`` = (t, x, y, valid), ``world`` = the true room) and returns figures.

* **coverage**: the share of trip time with a valid fix, from the first fix on: a moment is
  covered when the latest fix at or before it is valid and at most ``stale_s`` old (what
  guidance can act on). Counted per trip, summed over trips.
* **error** of valid fixes against the truth at the fix's time (the walker's track is linearly
  interpolated; it only has points while the walker moves, so a gap means standing still).
* **in_wall**: valid fixes inside a wall cell of the true room or off its grid; **in_furniture**:
  valid fixes inside furniture (a head can lean over a table edge, so this is not a failure by
  itself). Walls are the cells of full wall height (``Occupancy.height_m``), or every solid cell
  when the room has no heights.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from uwbnav.sim.collision import WALL_HEIGHT_M

#: A valid fix older than this no longer covers the moment (the daemon's anchor_stale_s).
STALE_S = 1.5


def truth_xy(track: Sequence[tuple[float, float, float, float]], t: float) -> tuple[float, float]:
    """The walker's true (x, y) at ``t``, interpolated along the track (held before and after it)."""
    if not track:
        raise ValueError("empty track")
    ts = [p[0] for p in track]
    i = bisect.bisect_right(ts, t) - 1
    if i < 0:
        return (track[0][1], track[0][2])
    if i + 1 >= len(track):
        return (track[-1][1], track[-1][2])
    t0, x0, y0, _ = track[i]
    t1, x1, y1, _ = track[i + 1]
    if t1 <= t0:
        return (x1, y1)
    w = (t - t0) / (t1 - t0)
    return (x0 + w * (x1 - x0), y0 + w * (y1 - y0))


def _cell_kind(world: Any, x: float, y: float) -> str:
    """ "free", "wall" (or off the grid) or "furniture" in the true room."""
    r, c = world.cell_of(x, y)
    rows, cols = world.shape
    if not (0 <= r < rows and 0 <= c < cols):
        return "wall"
    if not world.blocked[r, c]:
        return "free"
    h = getattr(world, "height_m", None)
    if h is None or h[r, c] >= WALL_HEIGHT_M:
        return "wall"
    return "furniture"


def _covered_s(
    fixes: Sequence[tuple[float, float, float, bool]], t_end: float, stale_s: float
) -> tuple[float, float]:
    """(covered seconds, span seconds) of one trip, from its first fix to ``t_end``."""
    if not fixes:
        return (0.0, 0.0)
    covered = 0.0
    for (t, _, _, valid), nxt in zip(fixes, [*fixes[1:], None], strict=True):
        t_next = t_end if nxt is None else nxt[0]
        if valid and t_next > t:
            covered += min(t_next - t, stale_s)
    return (covered, max(t_end - fixes[0][0], 0.0))


def fix_quality(results: Iterable[Any], *, stale_s: float = STALE_S) -> dict[str, Any]:
    """Coverage, error distribution of valid fixes and valid fixes in walls, over trips.

    Returns ``{"trips", "fixes", "valid_fixes", "coverage", "error_mean_m", "error_p50_m",
    "error_p90_m", "error_max_m", "in_wall", "in_furniture"}`` (errors NaN without a valid fix;
    ``coverage`` is a share 0..1).
    """
    errors: list[float] = []
    covered = span = 0.0
    n_trips = n_fixes = n_valid = in_wall = in_furn = 0
    for res in results:
        n_trips += 1
        fixes = list(res.fixes)
        track = list(res.track)
        n_fixes += len(fixes)
        if not fixes or not track:
            continue
        t_end = max(track[-1][0], fixes[-1][0])
        c, s = _covered_s(fixes, t_end, stale_s)
        covered += c
        span += s
        world = getattr(res, "world", None)
        for t, x, y, valid in fixes:
            if not valid:
                continue
            n_valid += 1
            tx, ty = truth_xy(track, t)
            errors.append(math.hypot(x - tx, y - ty))
            if world is not None:
                kind = _cell_kind(world, x, y)
                in_wall += kind == "wall"
                in_furn += kind == "furniture"
    e = np.asarray(errors, dtype=float)

    def q(v: float) -> float:
        return round(float(np.percentile(e, v)), 4) if e.size else math.nan

    return {
        "trips": n_trips,
        "fixes": n_fixes,
        "valid_fixes": n_valid,
        "coverage": round(covered / span, 4) if span > 0 else 0.0,
        "error_mean_m": round(float(e.mean()), 4) if e.size else math.nan,
        "error_p50_m": q(50),
        "error_p90_m": q(90),
        "error_max_m": round(float(e.max()), 4) if e.size else math.nan,
        "in_wall": in_wall,
        "in_furniture": in_furn,
    }
