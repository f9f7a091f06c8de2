"""How good the daemon's fixes were on simulated trips: coverage, error of valid fixes, fixes in walls.

Pure: takes :class:`uwbnav.sim.trial.TrialResult` objects (their ``track`` = (t, x, y,
bearing) truth, ``fixes`` = (t, x, y, valid, error_m), ``world`` = the true room) and returns
figures.

* **coverage**: the share of trip time with a valid fix: a moment is covered when the latest
  fix at or before it is valid and at most ``stale_s`` old (what guidance can act on). Counted
  per trip from ``startup_s`` after the trip's first moment (the filter's first fix needs a few
  ranges), summed over trips; a trip without a single fix counts as uncovered throughout
  (``no_fix_trips``), not as missing.
* **error** of valid fixes against the truth at the fix's time (the walker's track is linearly
  interpolated; it only has points while the walker moves, so a gap means standing still).
* **honesty** of the valid fixes' own 1σ estimates (``error_m``, radial: √(σx² + σy²)):
  ``sigma_p50_m``, the share of valid fixes within their 1σ and within 2σ, and
  ``error_over_sigma`` = RMS error / RMS 1σ. An honest radial 1σ of a 2-D Gaussian error holds
  ~63 % within it, ~98 % within twice it, and the ratio is 1; a 1σ three times the error holds
  nearly all fixes within it and reads ~0.35. The guide's track and walk detection scale with
  the 1σ, so an inflated one costs guidance as surely as a large error does.
* **in_wall**: valid fixes inside a wall cell of the true room or off its grid; **in_furniture**:
  valid fixes inside furniture (a head can lean over a table edge, so this is not a failure by
  itself). Walls are the cells of full wall height (``Occupancy.height_m``), or every solid cell
  when the room has no heights.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uwbnav.sim.collision import WALL_HEIGHT_M

#: A valid fix older than this no longer covers the moment (the daemon's anchor_stale_s).
STALE_S = 1.5
#: Coverage is counted from this long after a trip's first moment: a first fix needs a round
#: of ranges from every anchor in reach (0.5 s at 8 Hz over four) and a few more to settle.
STARTUP_S = 1.0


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
    fixes: Sequence[tuple[float, float, float, bool, float]], t_start: float, t_end: float, stale_s: float
) -> tuple[float, float]:
    """(covered seconds, span seconds) of one trip between ``t_start`` and ``t_end``."""
    span = max(t_end - t_start, 0.0)
    covered = 0.0
    if not fixes:
        return (0.0, span)
    for (t, _, _, valid, _), nxt in zip(fixes, [*fixes[1:], None], strict=True):
        t_next = t_end if nxt is None else nxt[0]
        if valid and t_next > t:
            # [t, min(t_next, t + stale)] clipped to the counted span
            lo, hi = max(t, t_start), min(t_next, t + stale_s, t_end)
            covered += max(hi - lo, 0.0)
    return (covered, span)


#: The figures a batch reports for its positioning (``simulate --json``, ``bench sim``): all of
#: :func:`fix_quality` but the raw fix count.
BATCH_FIGURES = (
    "trips", "valid_fixes", "coverage", "no_fix_trips", "error_mean_m", "error_p50_m",
    "error_p90_m", "error_p99_m", "error_max_m", "over_0_6_m", "trips_over_0_6_m", "sigma_p50_m",
    "within_sigma", "within_2sigma", "error_over_sigma", "in_wall", "in_furniture",
)  # fmt: skip


def fix_quality(
    results: Iterable[Any], *, stale_s: float = STALE_S, startup_s: float = STARTUP_S
) -> dict[str, Any]:
    """Coverage, error distribution of valid fixes and valid fixes in walls, over trips.

    Returns ``{"trips", "fixes", "valid_fixes", "coverage", "no_fix_trips", "error_mean_m",
    "error_p50_m", "error_p90_m", "error_p99_m", "error_max_m", "over_0_6_m", "trips_over_0_6_m",
    "sigma_p50_m", "within_sigma", "within_2sigma", "error_over_sigma", "in_wall", "in_furniture"}``
    (errors NaN without a valid fix; ``coverage`` and the ``within_*`` are shares 0..1;
    ``over_0_6_m``: valid fixes more than 0.6 m off, and in how many trips).
    """
    errors: list[float] = []
    sigmas: list[float] = []
    covered = span = 0.0
    n_trips = n_fixes = n_valid = in_wall = in_furn = no_fix = over = trips_over = 0
    for res in results:
        n_trips += 1
        fixes = list(res.fixes)
        track = list(res.track)
        n_fixes += len(fixes)
        if not track:
            continue
        no_fix += not fixes
        t_end = max(track[-1][0], fixes[-1][0]) if fixes else track[-1][0]
        c, s = _covered_s(fixes, track[0][0] + startup_s, t_end, stale_s)
        covered += c
        span += s
        world = getattr(res, "world", None)
        trip_over = 0
        for t, x, y, valid, sigma in fixes:
            if not valid:
                continue
            n_valid += 1
            tx, ty = truth_xy(track, t)
            errors.append(math.hypot(x - tx, y - ty))
            sigmas.append(sigma if math.isfinite(sigma) else math.inf)
            trip_over += errors[-1] > 0.6
            if world is not None:
                kind = _cell_kind(world, x, y)
                in_wall += kind == "wall"
                in_furn += kind == "furniture"
        over += trip_over
        trips_over += trip_over > 0
    e = np.asarray(errors, dtype=float)
    s = np.asarray(sigmas, dtype=float)

    def q(v: float) -> float:
        return round(float(np.percentile(e, v)), 4) if e.size else math.nan

    def share(v: np.ndarray) -> float:
        return round(float(v.mean()), 4) if e.size else math.nan

    finite = np.isfinite(s)
    rms_sigma = float(np.sqrt(np.mean(s[finite] ** 2))) if finite.any() else math.nan
    rms_error = float(np.sqrt(np.mean(e[finite] ** 2))) if finite.any() else math.nan

    return {
        "trips": n_trips,
        "fixes": n_fixes,
        "valid_fixes": n_valid,
        "coverage": round(covered / span, 4) if span > 0 else 0.0,
        "no_fix_trips": no_fix,
        "error_mean_m": round(float(e.mean()), 4) if e.size else math.nan,
        "error_p50_m": q(50),
        "error_p90_m": q(90),
        "error_p99_m": q(99),
        "error_max_m": round(float(e.max()), 4) if e.size else math.nan,
        "over_0_6_m": over,
        "trips_over_0_6_m": trips_over,
        "sigma_p50_m": round(float(np.median(s)), 4) if e.size else math.nan,
        "within_sigma": share(e <= s),
        "within_2sigma": share(e <= 2.0 * s),
        "error_over_sigma": round(rms_error / rms_sigma, 3) if rms_sigma > 0 else math.nan,
        "in_wall": in_wall,
        "in_furniture": in_furn,
    }


# ---------------------------------------------------------------------- scripted walks


@dataclass
class ScriptedWalk:
    """One scripted walk: the truth, the daemon's fixes, the true room, and per-update times.

    Shaped like a :class:`~uwbnav.sim.trial.TrialResult` for :func:`fix_quality` (``track``,
    ``fixes``, ``world``); ``update_s`` holds the wall-clock time of every ``Positioner.update``.
    """

    seed: int
    track: list[tuple[float, float, float, float]]
    fixes: list[tuple[float, float, float, bool, float]]
    world: Any
    walked_m: float
    update_s: list[float] = field(default_factory=list)
    counters: dict[str, int] = field(default_factory=dict)


def _walk_positions(path_xy: Sequence[tuple[float, float]], speed: float, settle_s: float, dt: float):
    """(t, x, y, bearing) every ``dt`` along a polyline at ``speed``, after standing ``settle_s``."""
    from uwbnav.frames import bearing_deg

    pts = [(float(x), float(y)) for x, y in path_xy]
    seg = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(pts)]
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    total = float(cum[-1])
    out = []
    t = 0.0
    first_b = bearing_deg(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1]) if len(pts) > 1 else 0.0
    while True:
        s = min(max(t - settle_s, 0.0) * speed, total)
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        if i < 0 or not seg:
            x, y, b = pts[0][0], pts[0][1], first_b
        else:
            w = (s - cum[i]) / seg[i] if seg[i] > 0 else 0.0
            a, c = pts[i], pts[i + 1]
            x, y = a[0] + w * (c[0] - a[0]), a[1] + w * (c[1] - a[1])
            b = bearing_deg(c[0] - a[0], c[1] - a[1])
        out.append((t, x, y, b))
        if s >= total:
            break
        t = round(t + dt, 6)
    return out, total


def scripted_walk(
    map_name: str,
    seed: int,
    *,
    min_trip_m: float = 8.0,
    radio: Any = None,
    positioning: Any = None,
    heading: bool = True,
) -> ScriptedWalk:
    """Positioning alone on a walk along a planned route (no guidance, no walker model).

    From one seed: a random free start and a destination of the map (≥ ``min_trip_m`` away
    along the route), the daemon's own ``RoutePlanner`` route, walked at a constant
    U(0.4, 1.0) m/s facing along it after 2 s of standing; the sim radio (device list, host
    requests every 0.25 s when ``uwb.anchor_select = "map"``) ranges from the true position;
    the daemon's own ``Positioner`` (``build_navigator`` of the sim config) turns them into
    fixes. What guidance does, or whether a trip would arrive, cannot change these figures.
    With ``heading`` the sim IMU's headings (20 Hz, noise and drift) reach the Positioner as
    the daemon's navigator hands them on. ``radio`` (a ``RadioParams``) and ``positioning`` (a
    ``PositioningParams``) override the defaults, for experiments.
    """
    import time

    from uwbnav.errors import MapError
    from uwbnav.planning import RoutePlanner
    from uwbnav.sim.imu import Imu, ImuParams, Motion
    from uwbnav.sim.radio import Radio, RadioParams
    from uwbnav.sim.trial import _sim_config, build_daemon, bundled_map, room_occupancy
    from uwbnav.sim.world import ANCHOR_REQUEST_S, make_rngs

    path = str(bundled_map(map_name))
    cfg = _sim_config(path, None)
    nav = build_daemon(cfg)
    pos = nav.positioner
    if positioning is not None:
        from uwbnav.positioning import Positioner

        pos = Positioner(
            pos.anchors, method=pos.method, tag_height_m=pos.tag_height_m, params=positioning,
            free_space=pos.free_space,
        )  # fmt: skip
    navmap = nav.navmap
    occ = room_occupancy(navmap, path)
    rng_world, rng_radio, rng_imu, rng_speed = make_rngs(seed)
    planner = RoutePlanner(navmap)
    x0, x1, y0, y1 = occ.extent_m
    route = None
    for _ in range(2000):
        x, y = float(rng_world.uniform(x0, x1)), float(rng_world.uniform(y0, y1))
        if occ.clearance_m(x, y, 0.8) < 0.6:
            continue
        d = navmap.destinations[int(rng_world.integers(len(navmap.destinations)))]
        res = planner.plan((x, y), (d.x_m, d.y_m))
        if res.reachable and res.length_m >= min_trip_m and len(res.path_xy) >= 2:
            route = res.path_xy
            break
    if route is None:
        raise MapError(f"{map_name}: no scripted walk found for seed {seed}")
    speed = float(rng_speed.uniform(0.4, 1.0))
    truth, total = _walk_positions(route, speed, 2.0, 0.02)
    tag_h = float(cfg.uwb.tag_height_m or 1.7)
    radio_ = Radio(list(navmap.anchors), occ, radio or RadioParams(), rng_radio)
    ask = getattr(cfg.uwb, "anchor_select", "bridge") == "map"
    heading_offset = float(cfg.imu.heading_offset_deg)
    t_end = truth[-1][0]
    ts = np.array([p[0] for p in truth])
    fixes: list[tuple[float, float, float, bool, float]] = []
    times: list[float] = []
    next_req = -math.inf
    imu = Imu(ImuParams(), rng_imu, heading_offset_deg=heading_offset)
    while radio_.next_t <= t_end:
        t = radio_.next_t
        while heading and imu.next_t <= t:
            j = min(int(np.searchsorted(ts, imu.next_t)), len(truth) - 1)
            # the walk stands for its first 2 s, then goes at one speed to the end
            walking = 2.0 <= imu.next_t < t_end
            h = imu.measure(truth[j][3], Motion(speed if walking else 0.0))
            pos.set_heading(h.t, (h.yaw_deg + heading_offset) % 360.0, h.lin_acc_mps2)
            f = pos.coast(h.t)  # as the daemon does with every heading
            if f is not None:
                fixes.append((f.t, f.x_m, f.y_m, f.valid, f.error_m))
        i = min(int(np.searchsorted(ts, t)), len(truth) - 1)
        _, x, y, b = truth[i]
        if ask and t >= next_req:
            next_req = t + ANCHOR_REQUEST_S
            radio_.request(pos.preferred_anchors())
        rec = radio_.measure((x, y, tag_h), b)
        if rec is None:
            continue
        c0 = time.perf_counter()
        f = pos.update(rec)
        times.append(time.perf_counter() - c0)
        if f is not None:
            fixes.append((f.t, f.x_m, f.y_m, f.valid, f.error_m))
    track = [p for p in truth if p[0] >= 2.0 - 1e-9] or truth
    # The standing part counts as truth too: hold the start point from t = 0.
    track = [(0.0, truth[0][1], truth[0][2], truth[0][3]), *track]
    return ScriptedWalk(seed, track, fixes, occ, total, times, dict(pos.stats))
