"""The facade the daemon drives: ranges in, :class:`~uwbnav.records.Fix` records out.

Three methods:

* ``ls``: the paper's eq. 7 once per epoch (one range per anchor, collected within
  ``epoch_window_s``);
* ``robust``: the robust nonlinear fix once per epoch, with NLOS rejection and the common
  range offset carried over from epoch to epoch;
* ``filter`` (default): the range-by-range EKF, one fix per range once initialised from a
  robust fix; gates NLOS ranges, restarts after a gap or a jump.

``update`` never raises on bad data: NaN, negative or absurd ranges, unknown anchors and
out-of-order times are skipped and counted in ``stats``. A fix not trustworthy for guidance
has ``valid=False`` and says why in ``note``.

Given the floor plan (``free_space``, a :class:`~uwbnav.positioning.mapfit.FreeSpace`), every
fix is kept out of walls and off-map space, and a range over a link the plan says crosses a
wall is de-biased and down-weighted (docs/positioning.md, "Map-aware positioning").

The IMU's records reach it through ``set_heading(t, bearing, lin_acc_mps2)``: the heading is the
particles' direction of motion, the linear acceleration feeds :attr:`Positioner.gait` (a
:class:`~uwbnav.positioning.gait.StandWalkDetector`), whose belief ``walking_belief(t)`` can nudge
the particles' standing/walking state (``stand_walk_weight`` > 0; off by default, "Standing or
walking").
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwbnav.errors import AnchorError
from uwbnav.positioning.anchors import Anchor, anchor_array
from uwbnav.positioning.calibration import Calibration
from uwbnav.positioning.ekf import RangeEKF
from uwbnav.positioning.eq7 import needs_planar, solve_eq7
from uwbnav.positioning.gait import StandWalkDetector
from uwbnav.positioning.mapfit import FreeSpace
from uwbnav.positioning.params import PositioningParams
from uwbnav.positioning.particles import MapParticleFilter
from uwbnav.positioning.quality import geometric_error_m, sigma_factor, weighted_error_m
from uwbnav.positioning.robust import solve_robust
from uwbnav.positioning.solution import Solution
from uwbnav.records import Fix, Range

METHODS = ("ls", "robust", "filter")

#: An anchor heard within the last this many rounds of ranges (one round = one range per
#: anchor) is expected to report again; the filter waits for it (up to ``epoch_window_s``)
#: before starting a track. Counted in ranges, not seconds, so that the long pauses of a bursty
#: source do not make live anchors look dead, while a dead anchor soon stops delaying starts.
_ALIVE_ROUNDS = 3

#: Weight of a new epoch in the running common-offset estimate (robust mode, uncalibrated).
_OFFSET_EMA = 0.1

#: Wall length on a link at which ``wall_sigma_m`` applies in full (two walls, or one grazed).
_FULL_WALL_M = 0.5
#: Seed of the particle filter's generator: a replay of the same ranges gives the same fixes.
_PF_SEED = 13
#: Smallest 1σ spread of a new particle cloud around the robust fix that starts a track (m).
_PF_INIT_SIGMA_M = 0.3

#: Ranges heard within this long (s) locate a tag that has no fix yet, for the anchor choice.
_ROUGH_RECENT_S = 3.0

#: A start after a gap is fused with the last track's end when within this many joint 1σ of
#: it; the last track's spread grows by this (m/√s per axis) while the tag is not heard, and
#: a start's error counts as at least the floor (m).
_FUSE_GATE = 2.5
_STILL_DIFFUSION_MPS = 0.02
_FUSE_FLOOR_M = 0.03

#: A new particle cloud gives valid fixes once ranges from this many anchors have weighed it,
#: and, while it is younger than this (s), only while its own 1σ spread is at most this (m).
_PF_SETTLE_ANCHORS = 3
_PF_YOUNG_S = 3.0
_PF_YOUNG_SIGMA_M = 0.35

#: The cloud and the EKF disagree when further apart than this (m) and 3× their joint spread;
#: then this share of the cloud is drawn anew around the EKF, at most this often (s).
_PF_EKF_GAP_M = 1.0
_PF_INJECT_SHARE = 0.3
_PF_INJECT_EVERY_S = 1.0

#: After the map had to move the estimate too far, fixes stay invalid this long (s).
_MAP_PUSH_HOLD_S = 1.0
#: Anchors whose plan positions lie within this of one straight line range the same to a point
#: and to its mirror image across the line (a clinic row of anchors at one height).
_COLLINEAR_M = 0.3
#: ... and a mirror image further than this from the fix (where the map allows it) makes the fix
#: ambiguous: the error it may hide (clinic stress trip 37: a valid fix 3.96 m off, the cloud on
#: the mirror side of A6-A8's line).
_MIRROR_MAX_M = 0.6
#: ... and for this long after, a fix stays invalid: a cloud that settled on the mirror side is
#: not moved by the first range from an anchor off the line (it reads as an outlier), so the
#: first fixes with that anchor are still the mirror's (trip 37: 3.74 m off with A12 heard)
_MIRROR_HOLD_S = 2.0

#: The ranges-only track is trapped at a wall when it disagrees with a cloud this tight (m) for
#: this long (s) while the map keeps pushing it: it is re-seated at the cloud.
_EKF_TRAPPED_S = 3.0
_EKF_TRAP_CLOUD_SIGMA_M = 0.2

#: A jump fix must be confirmed by an independent one within this long (s).
_JUMP_CONFIRM_S = 2.0

#: A heading older than this (s) is not used as the direction of motion.
_HEADING_STALE_S = 0.5
#: Coasting (``coast_s``): a fix from the cloud's prediction once no range has come for this
#: long (the tag ranges 8-10 times a second: two or three missed), at most this often (the IMU
#: gives headings 20 times a second)
_COAST_AFTER_S = 0.3
_COAST_EVERY_S = 0.1
#: ... and the pace its uncertainty grows at until the cloud has learnt the wearer's own
_COAST_PACE_MPS = 1.0

#: A wall link's spread below its expected bias, as a share of ``wall_sigma_m`` (above: 2 − it).
_SHORT_SHARE = 0.6


@dataclass(frozen=True, slots=True)
class AnchorHealth:
    """What the positioner knows about one anchor now (for the status page and the journal).

    ``last_heard_t``: time of its latest range (None: never); ``last_used_t``: of its latest range
    the filter applied; ``in_use``: it counts towards the current fix (applied within
    ``anchor_stale_s``); ``wall_m``: metres of wall the floor plan puts between the current
    estimate and it (None without a map or an estimate).
    """

    id: str
    last_heard_t: float | None
    last_used_t: float | None
    in_use: bool
    wall_m: float | None = None


class Positioner:
    """Turns a stream of ranges into fixes. See the module docstring for the methods."""

    def __init__(
        self,
        anchors: Sequence[Anchor],
        *,
        method: str = "filter",
        tag_height_m: float | None = None,
        calibration: Calibration | None = None,
        params: PositioningParams = PositioningParams(),  # noqa: B008 (frozen, so sharing is safe)
        free_space: FreeSpace | None = None,
    ) -> None:
        if method not in METHODS:
            raise AnchorError(f"unknown positioning method {method!r}; choose from {', '.join(METHODS)}")
        if len(anchors) < 3:
            raise AnchorError(f"{len(anchors)} anchor(s) configured, at least 3 are needed")
        if tag_height_m is not None and not math.isfinite(tag_height_m):
            raise AnchorError(f"tag height must be a finite number of metres, got {tag_height_m!r}")
        self.anchors = list(anchors)
        self.method = method
        self.tag_height_m = tag_height_m
        self.calibration = calibration
        self.params = params
        self._by_id = {a.id: a for a in self.anchors}
        self._xyz = {a.id: np.array(a.xyz) for a in self.anchors}
        self.planar = needs_planar(self.anchors) or tag_height_m is not None
        self.free_space = free_space
        #: standing or walking, from the IMU's linear acceleration (set_heading feeds it)
        self.gait = StandWalkDetector()
        self.stats: dict[str, int] = {}
        self.last_ranges: dict[str, Range] = {}
        self.last_fix: Fix | None = None
        self.reset()

    # ---- public ------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the track (keeps stats and the configured anchors)."""
        self._epoch: dict[str, tuple[float, float, float]] = {}  # anchor -> (t, range, sigma factor)
        self._epoch_t0: float | None = None
        self._epoch_done = False
        self._t_last: float | None = None
        self._offset_est = 0.0
        self._offset_n = 0
        self._prev_fix: Fix | None = None
        self._last_valid: Fix | None = None
        self._ekf: RangeEKF | None = None
        self._recent: dict[str, tuple[float, float, float]] = {}  # latest per anchor, filter init
        self._n_ranges = 0  # ranges seen by the filter, and the count at each anchor's latest
        self._heard_at: dict[str, int] = {}
        self._applied_t: dict[str, float] = {}
        self._last_applied_t = -math.inf
        self._last_range_t = -math.inf  # the filter's latest range, applied or not
        self._coast_t = -math.inf  # the latest coasting fix (see coast)
        self._coast_ok = False  # the fix coasting continues from was valid
        self._coast_at = (0.0, 0.0, 0.0)  # the latest coasting fix: (x, y, 1σ)
        # One "round" = one range from each anchor the source ranges with: all of them with a few
        # anchors, the bridge's short device list (DW1000Ranging: 4) with many.
        self._round = min(len(self.anchors), max(self.params.select_count, 4))
        self._outcomes: deque[bool] = deque(maxlen=3 * self._round)  # True = gated
        self._innov: deque[float] = deque(maxlen=2 * self._round)
        self._gated_run: set[str] = set()  # anchors gated since the last applied range
        # A jump fix waiting for an independent one: (time, fix, time of each range it used).
        self._jump_cand: tuple[float, Solution, dict[str, float]] | None = None
        self._z_est: float | None = self.tag_height_m
        self._prev_xy: tuple[float, float] | None = None  # last constrained estimate
        self._link_sigma: dict[str, float] = {}  # range noise (1σ) last used per anchor
        self._mirror_t = -math.inf  # last fix whose anchors lay in one line (see _mirror_possible)
        # anchor set -> (centre, normal) of the line it lies in, None if it does not: the set
        # changes far less often than a fix is made
        self._lines: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray] | None] = {}
        self._map_moved_m = 0.0  # how far the map constraint moved the latest estimate
        self._map_push_t = -math.inf  # when it last moved it further than a fix may be moved
        self._asked_since: dict[str, float] = {}  # anchor -> since when it is asked for, unheard
        self._benched_until: dict[str, float] = {}  # anchor -> not asked for until then
        # The common offset is a property of the radios, not of the track: it survives restarts.
        self._offset_carry: tuple[float, float, float] | None = None  # (t, offset, sigma)
        self._anchor_carry: dict[str, tuple[float, float]] = {}  # each anchor's own: (mean, sigma)
        self._dropped: tuple[float, float, float, float] | None = None  # last track's (t, x, y, σ)
        self._gap_from: tuple[float, float, float, float] | None = None  # ... ended by a gap
        self._fused_start = False  # the start being made continues the last track
        self._link_wall = 0.0  # wall metres on the latest range's link (0: line of sight)
        self._pf: MapParticleFilter | None = None
        self._pf_xy: tuple[float, float] = (0.0, 0.0)  # the cloud's mean, kept out of walls
        self._pf_sigma = 0.0  # its 1σ horizontal spread
        self._pf_rng = np.random.default_rng(_PF_SEED)
        self._pf_weighed_by: set[str] = set()  # anchors whose ranges weighed the cloud since its start
        self._pf_started_t = -math.inf  # when the current cloud was started
        self._pf_disagrees = False  # the cloud and the EKF are further apart than both allow
        self._pf_agree_t: float | None = None  # when the cloud and the EKF last clearly agreed
        self._pace_mps: float | None = None  # the wearer's walking pace, as the last cloud learnt it
        self._pf_inject_t = -math.inf
        self._heading: tuple[float, float] | None = None  # (t, compass bearing) from the IMU
        self.last_ranges = {}

    def update(self, rng: Range) -> Fix | None:
        """Feed one range; returns a fix when one is due, else ``None``. Never raises on bad data."""
        accepted = self._accept(rng)
        if accepted is None:
            return None
        t, range_m, factor = accepted
        try:
            if self.method == "filter":
                return self._filter_update(rng.anchor, t, range_m, factor)
            return self._epoch_update(rng.anchor, t, range_m, factor)
        except (np.linalg.LinAlgError, AnchorError, FloatingPointError, ValueError):
            # Degenerate numbers (e.g. the tag exactly on an anchor): skip, count, carry on.
            self._count("solver_failed")
            return None

    def coast(self, t: float) -> Fix | None:
        """A fix at ``t`` from the particle cloud walked on by the IMU, while no range comes.

        A body or a crowd between the tag and every anchor silences the ranges for a second or
        two; without this the fixes stop, guidance says "Stop. Position lost." to someone who
        was walking fine, and the track restarts from scratch when the ranges come back. The
        cloud already walks each particle along the heading at the wearer's stand/walk state
        and pace between ranges; here a copy of it is moved on to ``t`` (the cloud itself waits
        for the next range, so range fixes are unchanged) and its mean and spread are the fix,
        noted as coasting, its 1σ the spread and half the walk since the last range (so it
        turns invalid by itself when it no longer knows). Only with a map (the cloud), a fresh
        heading and a valid fix before the gap, from ``_COAST_AFTER_S`` into the gap for at most
        ``coast_s`` and at most every ``_COAST_EVERY_S``; ``None`` otherwise. Call it with every
        heading (the daemon does); it never raises on bad input.
        """
        p = self.params
        pf, ekf = self._pf, self._ekf
        if p.coast_s <= 0.0 or pf is None or ekf is None or self.method != "filter":
            return None
        try:
            t = float(t)
        except (TypeError, ValueError):
            return None
        since = t - self._last_range_t
        if not (math.isfinite(t) and _COAST_AFTER_S <= since <= p.coast_s):
            return None
        if t - self._coast_t < _COAST_EVERY_S or pf.t is None or t <= pf.t:
            return None
        if self._coast_t < self._last_range_t:
            # the first of this gap: only a track that was good before it is carried on
            self._coast_ok = self.last_fix is not None and self.last_fix.valid
        heading = self._heading_at(t)
        if not self._coast_ok or heading is None:
            return None
        # without ranges the helmet's stand/walk detector is the only word on whether the wearer
        # still walks: the cloud takes it at full weight (between ranges its weight is a tunable)
        belief = self.walking_belief(t)
        gait = None if belief is None else (belief, 1.0, p.stand_walk_rate_hz)
        # a forecast on a copy of the cloud: the fixes from ranges stay what they were
        got = pf.forecast(t, heading, gait)
        if got is None:
            self._coast_ok = False  # every particle walked into a wall: nothing left to coast on
            return None
        x, y, spread = self._cloud_point(*got)
        # The cloud walks on as its particles do between ranges, but without ranges it cannot
        # see the wearer stop, set off or turn, which they may have done at any moment of the
        # gap: half the walk at their pace since the last range is added to its spread (replays
        # of 30 clinic trips: with the spread alone, coasting fixes 1.0-1.2 m off stayed valid)
        pace = pf.pace_mps if pf.pace_mps is not None else _COAST_PACE_MPS
        sigma = math.hypot(spread, 0.5 * pace * since)
        self._coast_t = t
        self._coast_at = (x, y, sigma)
        self._count("coast")
        return self._filter_fix(
            t,
            f"coasting on the IMU: no range for {since:.1f} s",
            fresh_at=self._last_applied_t,
            at=self._coast_at,
        )

    def set_heading(
        self, t: float, bearing_deg: float, lin_acc_mps2: tuple[float, float, float] | None = None
    ) -> None:
        """The wearer's heading (map compass bearing, degrees) from the IMU at time ``t``, and
        the IMU's linear acceleration (m/s², sensor axes) when it has one.

        The particle filter takes the heading as the direction the wearer walks in
        (docs/positioning.md, "Heading-aided motion"; a heading older than ``heading_stale_s``
        is not used) and the acceleration's stand/walk belief (:attr:`gait`) as how likely the
        wearer walks ("Standing or walking").
        """
        self.gait.add(t, lin_acc_mps2)
        try:
            t, b = float(t), float(bearing_deg)
        except (TypeError, ValueError):
            return
        if math.isfinite(t) and math.isfinite(b):
            self._heading = (t, b % 360.0)

    def walking_belief(self, t: float) -> float | None:
        """How likely the wearer walks at ``t`` (0..1) from the IMU's acceleration; ``None``
        without recent linear acceleration (old logs, recordings, a lost IMU)."""
        return self.gait.p_walking(t)

    def _gait_at(self, t: float) -> tuple[float, float, float] | None:
        w = self.params.stand_walk_weight
        if w <= 0.0:
            return None
        p = self.walking_belief(t)
        return None if p is None else (p, w, self.params.stand_walk_rate_hz)

    def _heading_at(self, t: float) -> float | None:
        h = self._heading
        if h is None or abs(t - h[0]) > _HEADING_STALE_S:
            return None
        return h[1]

    def set_free_space(self, free_space: FreeSpace | None) -> None:
        """Use another floor plan (the map was reloaded); the track itself is kept."""
        self.free_space = free_space
        self._prev_xy = None
        if self._ekf is not None and self._uses_particles():
            # Furniture moved: the cloud moves to the new plan and drops the particles that are
            # now inside something; only when none is left does it start again from the EKF.
            assert free_space is not None
            if self._pf is None or not self._pf.set_free_space(free_space):
                self._pf_start(self._ekf)
            else:
                self._pf_sync(self._ekf)
        elif not self._uses_particles():
            self._pf = None

    def position_good(self, t: float) -> bool:
        """True while guidance can rely on the position: the latest fix is valid and recent.

        An anchor going quiet while this stays True is the caregiver's business (status page,
        journal), not the wearer's.
        """
        f = self.last_fix
        return f is not None and f.valid and t - f.t <= self.params.anchor_stale_s

    def anchor_health(self, t: float) -> dict[str, AnchorHealth]:
        """Per anchor, at time ``t``: when it was last heard and used, and whether it is in use."""
        p = self.params
        pos = self._estimate_xy()
        out: dict[str, AnchorHealth] = {}
        fix_anchors = set(self.last_fix.anchors) if self.last_fix is not None else set()
        for a in self.anchors:
            heard = self.last_ranges.get(a.id)
            used = self._applied_t.get(a.id) if self.method == "filter" else None
            if self.method != "filter" and a.id in fix_anchors and self.last_fix is not None:
                used = self.last_fix.t
            in_use = used is not None and t - used <= p.anchor_stale_s
            wall = None
            if self.free_space is not None and pos is not None:
                wall = self.free_space.wall_m(pos, a.id, (a.x_m, a.y_m))
            out[a.id] = AnchorHealth(a.id, None if heard is None else float(heard.t), used, in_use, wall)
        return out

    def preferred_anchors(self, k: int | None = None) -> tuple[str, ...]:
        """The anchors the bridge should range with now (best first), for ``uwb.anchor_select``.

        From the current estimate, each anchor's expected signal loss is ``20·log10(distance)``
        plus ``select_wall_db`` per wall the floor plan puts on the link; anchors beyond
        ``select_radius_m`` or ``select_max_loss_db``, and anchors recently asked for but not
        heard (``select_retry_s``), are left out. Of the ``k + 2`` strongest, the ``k`` with the
        smallest expected position error win: per-link noise from the plan (a link through
        walls counts for less), so three line-of-sight anchors on one line of a corridor lose
        to two of them plus one through a wall to the side. Without an estimate: every anchor.
        """
        p = self.params
        k = p.select_count if k is None else k
        pos = self._estimate_xy()
        now = self._t_last if self._t_last is not None else 0.0
        if pos is None:
            # No fix yet: the tag is near the anchor it reads the shortest range to. Choosing
            # from there keeps a tag whose firmware found four anchors on one line of a long
            # corridor (no 2-D fix at all) from waiting for ever for a fifth.
            pos = self._rough_xy(now)
        if pos is None:
            return tuple(a.id for a in self.anchors)
        scored = []
        for a in self.anchors:
            d = math.hypot(a.x_m - pos[0], a.y_m - pos[1])
            if d > p.select_radius_m or self._benched_until.get(a.id, -math.inf) > now:
                continue
            wall, walls = (0.0, 0)
            if self.free_space is not None:
                wall, walls = self.free_space.link(pos, a.id, (a.x_m, a.y_m))
            loss = 20.0 * math.log10(max(d, 1.0)) + p.select_wall_db * walls
            if loss > p.select_max_loss_db:
                continue
            sigma = math.hypot(p.range_sigma_m, p.wall_sigma_m * min(1.0, wall / _FULL_WALL_M))
            scored.append((loss, sigma, a))
        scored.sort(key=lambda v: v[0])
        if len(scored) <= k:
            chosen = tuple(a.id for _, _, a in scored)
        else:
            pool = scored[: k + 2]
            best: tuple[float, tuple[str, ...]] | None = None
            here = np.array([pos[0], pos[1], self._z_est if self._z_est is not None else 0.0])
            for combo in itertools.combinations(pool, k):
                xyz = anchor_array([a for _, _, a in combo])
                sig = np.array([s for _, s, _ in combo])
                err = weighted_error_m(xyz, here, sig, planar=True)
                if best is None or err < best[0]:
                    best = (err, tuple(a.id for _, _, a in combo))
            assert best is not None
            chosen = best[1] if math.isfinite(best[0]) else tuple(a.id for _, _, a in pool[:k])
        self._note_asked(chosen, now)
        return chosen

    def _note_asked(self, chosen: tuple[str, ...], now: float) -> None:
        """Bench anchors asked for ``select_retry_s`` without a single range back."""
        p = self.params
        for a in list(self._asked_since):
            if a not in chosen:
                del self._asked_since[a]
        for a in chosen:
            since = self._asked_since.setdefault(a, now)
            heard = self.last_ranges.get(a)
            if heard is not None and heard.t >= since:
                self._asked_since[a] = now  # it answers: restart its clock
            elif now - since > p.select_retry_s:
                self._benched_until[a] = now + 10.0 * p.select_retry_s
                del self._asked_since[a]

    def _rough_xy(self, now: float) -> tuple[float, float] | None:
        """Where the anchor with the shortest recent range hangs (None: nothing heard lately)."""
        recent = [r for r in self.last_ranges.values() if now - float(r.t) <= _ROUGH_RECENT_S]
        if not recent:
            return None
        a = self._by_id[min(recent, key=lambda r: float(r.range_m)).anchor]
        return (a.x_m, a.y_m)

    def _estimate_xy(self) -> tuple[float, float] | None:
        if self._ekf is not None and self._pf is not None:
            return self._pf_xy
        if self._ekf is not None:
            pos = self._ekf.position
            return (float(pos[0]), float(pos[1]))
        f = self.last_fix
        return None if f is None else (f.x_m, f.y_m)

    # ---- input checks ------------------------------------------------------------------------
    def _count(self, key: str) -> None:
        self.stats[key] = self.stats.get(key, 0) + 1

    def _accept(self, rng: Range) -> tuple[float, float, float] | None:
        p = self.params
        if not isinstance(rng, Range):
            self._count("not_a_range")
            return None
        if rng.anchor not in self._by_id:
            self._count("unknown_anchor")
            return None
        try:
            t, r = float(rng.t), float(rng.range_m)
        except (TypeError, ValueError):
            self._count("not_a_number")
            return None
        if not math.isfinite(t):
            self._count("bad_time")
            return None
        if not math.isfinite(r):
            self._count("not_finite")
            return None
        if r < p.min_range_m:
            self._count("negative")
            return None
        if r > p.max_range_m:
            self._count("too_far")
            return None
        if self._t_last is not None and t < self._t_last:
            if self._t_last - t > p.max_gap_s:
                self._count("clock_restart")  # a new recording or a restarted source
                self.reset()
            else:
                self._count("out_of_order")
                return None
        self._t_last = t
        self.last_ranges[rng.anchor] = rng
        if self.calibration is not None:
            r = self.calibration.correct(rng.anchor, r)
        return t, r, sigma_factor(rng)

    # ---- ls / robust: one solve per epoch ----------------------------------------------------
    def _epoch_update(self, anchor: str, t: float, range_m: float, factor: float) -> Fix | None:
        fix: Fix | None = None
        new_epoch = (
            self._epoch_t0 is None or anchor in self._epoch or t - self._epoch_t0 > self.params.epoch_window_s
        )
        if new_epoch:
            if not self._epoch_done and len(self._epoch) >= 3:
                fix = self._solve_epoch()
            self._epoch = {}
            self._epoch_t0 = t
            self._epoch_done = False
        self._epoch[anchor] = (t, range_m, factor)
        if len(self._epoch) == len(self.anchors):
            fix = self._solve_epoch()
            self._epoch_done = True
        return fix

    def _solve_epoch(self) -> Fix:
        p = self.params
        ranges = {a: v[1] for a, v in self._epoch.items()}
        t = max(v[0] for v in self._epoch.values())
        if self.method == "ls":
            sol = solve_eq7(self.anchors, ranges, tag_height_m=self.tag_height_m, planar=self.planar)
            xyz = anchor_array([self._by_id[a] for a in sol.anchors])
            err = geometric_error_m(
                xyz, sol.xyz, planar=sol.planar, sigma_m=p.range_sigma_m, residual_rms_m=sol.residual_m
            )
            sol = Solution(
                sol.x_m, sol.y_m, sol.z_m, sol.anchors, sol.residual_m, sol.planar, err, note=sol.note
            )
        else:
            calibrated = self.calibration is not None
            sol = solve_robust(
                self.anchors,
                ranges,
                tag_height_m=self.tag_height_m,
                sigma_m=p.range_sigma_m,
                gate_m=p.nlos_gate_m,
                offset_prior_m=0.0 if calibrated else self._offset_est,
                offset_sigma_m=p.calibrated_offset_sigma_m if calibrated else p.offset_prior_sigma_m,
            )
        fix = self._make_fix(t, sol)
        if self.method == "robust" and fix.valid and len(sol.anchors) >= 4 and not sol.rejected:
            self._offset_n += 1
            w = max(_OFFSET_EMA, 1.0 / self._offset_n)
            self._offset_est += w * (sol.offset_m - self._offset_est)
        return fix

    def _make_fix(self, t: float, sol: Solution) -> Fix:
        p = self.params
        notes = [sol.note] if sol.note else []
        valid = True
        if self.free_space is not None:
            x, y, moved = self.free_space.constrain(sol.x_m, sol.y_m)
            if moved > 0.0:
                notes.append(f"moved {moved:.2f} m out of a wall or off-map space")
                if moved > max(p.max_map_correction_m, 2.0 * sol.error_m):
                    valid = False
                sol = Solution(
                    x, y, sol.z_m, sol.anchors, sol.residual_m, sol.planar, sol.error_m,
                    sol.offset_m, sol.rejected, sol.note, sol.ambiguous,
                )  # fmt: skip
        if sol.residual_m > p.max_residual_m:
            valid = False
            notes.append(f"ranges disagree (residual {sol.residual_m:.2f} m)")
        if not sol.error_m <= p.max_error_m:
            valid = False
            notes.append(f"weak geometry or noisy ranges (error {sol.error_m:.2f} m)")
        if sol.ambiguous:
            valid = False
        if len(sol.anchors) < 4 and not self.planar:
            valid = False
            notes.append("3-D fix from fewer than 4 anchors")
        if valid and self._jumped(t, sol.x_m, sol.y_m):
            valid = False
            notes.append("jump faster than walking; waiting for confirmation")
        fix = Fix(
            t=t,
            x_m=sol.x_m,
            y_m=sol.y_m,
            z_m=sol.z_m,
            method=self.method,
            anchors=sol.anchors,
            residual_m=sol.residual_m,
            error_m=sol.error_m if math.isfinite(sol.error_m) else 99.0,
            valid=valid,
            planar=sol.planar,
            note="; ".join(notes),
        )
        return self._remember(fix)

    def _remember(self, fix: Fix) -> Fix:
        """Keep the fix as the previous one (and as the last valid one when it is)."""
        self._prev_fix = fix
        self.last_fix = fix
        if fix.valid:
            self._last_valid = fix
        return fix

    def _jumped(self, t: float, x: float, y: float) -> bool:
        """True when the fix moved faster than walking from both the previous and the last valid fix."""
        p = self.params

        def too_fast(ref: Fix | None) -> bool:
            if ref is None or t - ref.t > p.max_gap_s:
                return False
            dist = math.hypot(x - ref.x_m, y - ref.y_m)
            # Allow the noise of two fixes on top of the walking distance.
            return dist > p.max_speed_mps * max(t - ref.t, 0.0) + 3.0 * max(ref.error_m, p.range_sigma_m)

        return too_fast(self._prev_fix) and too_fast(self._last_valid)

    # ---- filter: one update per range --------------------------------------------------------
    def _filter_update(self, anchor: str, t: float, range_m: float, factor: float) -> Fix | None:
        p = self.params
        self._recent[anchor] = (t, range_m, factor)
        self._n_ranges += 1
        self._heard_at[anchor] = self._n_ranges
        # the cloud coasted through all of the gap since the last range (not one beyond coast_s)
        coasted = (
            self._coast_t > self._last_range_t
            and self._coast_ok
            and t - self._last_range_t <= p.coast_s + _COAST_AFTER_S
        )
        self._last_range_t = t
        ekf = self._ekf
        if ekf is not None and t - self._last_applied_t > p.max_gap_s:
            if coasted and self._pf is not None:
                # The cloud walked the wearer through the gap on the IMU: the ranges-only track
                # is re-seated where the cloud is, as wide as it has grown, instead of a restart
                # from a robust fix (which needs a round of ranges, can start a metre off, and
                # leaves the fixes invalid while a new cloud settles). The cloud weighs the new
                # ranges itself.
                x, y, sigma = self._coast_at
                ekf.move_to((x, y), max(sigma, _PF_INIT_SIGMA_M))
                self._count("coast_reseat")
            else:
                self._count("reinit_gap")
                self._drop_track()
                self._gap_from = self._dropped  # where the tag was, if the next start agrees
                ekf = None
        if ekf is None:
            ekf = self._try_init(t)
            if ekf is None:
                return None
            return self._filter_fix(t, "filter started from a robust fix")
        ekf.predict_to(t)
        range_m_raw = range_m
        range_m, var, var_long = self._link_model(anchor, ekf.position, range_m, factor)
        # An anchor's own offset is learnt from line-of-sight links only: through a wall the
        # error belongs to the wall, not to the anchor's antenna delay.
        own = anchor if self._link_wall == 0.0 else None
        y, s = ekf.innovation(self._xyz[anchor], range_m, var, own)
        if y > 0.0 and var_long > var:
            # A range through a wall errs long far more than short (a late or missing first
            # path): a long reading is believed less than a short one, a skewed likelihood in
            # two Gaussian halves.
            var = var_long
            y, s = ekf.innovation(self._xyz[anchor], range_m, var, own)
        if abs(y) > max(p.gate_sigma * math.sqrt(s), p.gate_floor_m):
            self._count("gated")
            self._outcomes.append(True)
            self._gated_run.add(anchor)
            jumped = self._confirmed_jump(t, self._jump_fix(t, ekf))
            if jumped is not None:
                # An independent, self-consistent fix from every anchor disagrees with the track:
                # the track is what is wrong (it followed a reflection, or the tag was carried).
                self._count("reinit_jump")
                self._drop_track()
                self._start_track(t, jumped)
                return self._filter_fix(t, "filter restarted after a jump")
        else:
            ekf.update(self._xyz[anchor], range_m, var, own)
            self._outcomes.append(False)
            self._gated_run.clear()
            self._applied_t[anchor] = t
            self._last_applied_t = t
            self._innov.append(y)
        self._apply_map(ekf)
        if self._pf is not None:
            self._pf_step(anchor, t, range_m_raw, factor, ekf)
        return self._filter_fix(t, "")

    def _uses_particles(self) -> bool:
        return self.free_space is not None and self.method == "filter" and self.params.particles > 0

    def _pf_start(self, ekf: RangeEKF) -> None:
        """A new particle cloud around the EKF's estimate (a track (re)start or a new map)."""
        assert self.free_space is not None and ekf.t is not None
        pf = MapParticleFilter(
            self.free_space,
            n=self.params.particles,
            accel_sigma_mps2=self.params.accel_sigma_mps2,
            rng=self._pf_rng,
        )
        if self._pf is not None:
            self._pace_mps = self._pf.pace_mps
        pf.pace_mps = self._pace_mps  # the wearer's pace outlives a cloud
        pos = ekf.position
        sigma = max(ekf.horizontal_sigma_m / math.sqrt(2.0), _PF_INIT_SIGMA_M)
        self._pf = pf if pf.init(ekf.t, (float(pos[0]), float(pos[1])), sigma) else None
        self._pf_weighed_by = set()
        self._pf_started_t = ekf.t
        self._pf_disagrees = False
        self._pf_agree_t = None
        if self._pf is not None:
            self._pf_sync(ekf)

    def _pf_step(self, anchor: str, t: float, range_m: float, factor: float, ekf: RangeEKF) -> None:
        """Move and weigh the cloud by one range (the EKF's common offset removed), then sync."""
        p = self.params
        pf = self._pf
        assert pf is not None
        pf.predict_to(t, self._heading_at(t), self._gait_at(t))
        ok = pf.update(
            anchor,
            self._xyz[anchor],
            float(ekf.position[2]),
            range_m - ekf.offset_m - ekf.anchor_offset_m(anchor),
            sigma_m=p.range_sigma_m * factor,
            wall_sigma_m=p.wall_noise_m,
            delay_m_per_m=p.wall_bias_m_per_m,
            delay_max_m=p.wall_bias_max_m,
            outlier_share=p.outlier_share,
        )
        if not ok:
            # Every particle ran into a wall or lost all weight: start again from the EKF.
            self._count("pf_restart")
            self._pf_start(ekf)
            return
        self._pf_weighed_by.add(anchor)
        self._pf_sync(ekf)
        self._pf_check(t, ekf)

    def _pf_check(self, t: float, ekf: RangeEKF) -> None:
        """Does the cloud still agree with the ranges-only track? If not, inject particles there.

        A cloud started from a fix a few metres off (three anchors, one reflected) can sit in
        the wrong room while every new range pulls the EKF back: the cloud's likelihood only
        compares particles with each other. When the two disagree by more than both spreads
        allow while the EKF's ranges agree with it, a share of the cloud is drawn anew around the
        EKF (at most once per second) and the fix is not valid until they agree again.
        """
        pf = self._pf
        assert pf is not None
        pos = ekf.position
        gap = math.hypot(self._pf_xy[0] - float(pos[0]), self._pf_xy[1] - float(pos[1]))
        lim = max(_PF_EKF_GAP_M, 3.0 * math.hypot(self._pf_sigma, ekf.horizontal_sigma_m))
        ekf_ok = sum(self._outcomes) <= self.params.gated_fraction_max * max(len(self._outcomes), self._round)
        self._pf_disagrees = gap > lim
        if gap <= 0.5 * _PF_EKF_GAP_M or self._pf_agree_t is None:
            self._pf_agree_t = t
        elif (
            self._pf_disagrees
            and t - self._pf_agree_t >= _EKF_TRAPPED_S
            and t - self._map_push_t < _MAP_PUSH_HOLD_S
            and self._pf_sigma <= _EKF_TRAP_CLOUD_SIGMA_M
            and len(self._pf_weighed_by) >= _PF_SETTLE_ANCHORS
            and t - self._pf_started_t >= _PF_YOUNG_S
        ):
            # The ranges-only track held at a wall by the map, away from a tight cloud that the
            # same ranges keep weighing there: the track is trapped (biased through-wall ranges
            # pull it into the wall, the projection holds it at the edge), not the cloud wrong
            # (clinic trip 79: the EKF 1.35 m off at a wall for 140 s, the cloud 0.02 m off,
            # every fix invalid while the wearer stood). It starts again from the cloud.
            ekf.move_to(self._pf_xy, max(self._pf_sigma, _PF_INIT_SIGMA_M))
            self._pf_agree_t = t
            self._count("ekf_reseat")
            return
        if self._pf_disagrees and ekf_ok and t - self._pf_inject_t >= _PF_INJECT_EVERY_S:
            self._pf_inject_t = t
            sigma = max(ekf.horizontal_sigma_m / math.sqrt(2.0), _PF_INIT_SIGMA_M)
            if pf.inject((float(pos[0]), float(pos[1])), sigma, _PF_INJECT_SHARE):
                self._count("pf_inject")
                self._pf_sync(ekf)

    def _pf_sync(self, ekf: RangeEKF) -> None:
        """Keep the cloud's mean (out of walls) and spread: the position the fix reports.

        The EKF itself is left alone: it stays the ranges-only track whose gating, jump test
        and map correction say whether the ranges agree with each other and with the map.
        """
        pf = self._pf
        assert pf is not None
        m, cov, _ = pf.moments()
        nx, ny, self._pf_sigma = self._cloud_point(m, cov)
        self._pf_xy = (nx, ny)

    def _cloud_point(self, mean: np.ndarray, cov: np.ndarray) -> tuple[float, float, float]:
        """(x, y, 1σ) of a cloud with this mean and covariance, the point kept out of walls."""
        fs = self.free_space
        assert fs is not None
        # A mean in a wall is a cloud split across it: the spread says so, the point must not.
        x, y, moved = fs.constrain(float(mean[0]), float(mean[1]))
        return x, y, math.sqrt(max(float(cov[0, 0] + cov[1, 1]), 0.0) + moved * moved)

    def _link_model(
        self, anchor: str, pos: np.ndarray, range_m: float, factor: float
    ) -> tuple[float, float, float]:
        """(range, variance, variance of a long reading) of one range, from the floor plan.

        A link through a wall reads long (excess delay in the material, a late first path):
        the expected bias is subtracted and the variance raised, so the filter neither drifts
        away from the wall side nor trusts such a range like a line-of-sight one. The error
        is skewed (rarely short, often much too long), so a reading longer than predicted gets
        twice the spread of a short one.
        """
        p = self.params
        sigma = p.range_sigma_m * factor
        var = var_long = sigma**2
        self._link_wall = 0.0
        if self.free_space is not None:
            a = self._by_id[anchor]
            wall = self.free_space.wall_m_at(float(pos[0]), float(pos[1]), anchor, (a.x_m, a.y_m))
            self._link_wall = wall
            if wall > 0.0:
                range_m -= min(p.wall_bias_m_per_m * wall, p.wall_bias_max_m)
                w = p.wall_sigma_m * min(1.0, wall / _FULL_WALL_M)
                var += (w * _SHORT_SHARE) ** 2
                var_long += (w * (2.0 - _SHORT_SHARE)) ** 2
        self._link_sigma[anchor] = math.sqrt((var + var_long) / 2.0)
        return range_m, var, var_long

    def _apply_map(self, ekf: RangeEKF) -> None:
        """Keep the filter's estimate out of walls and off-map space (the map constraint)."""
        self._map_moved_m = 0.0
        fs = self.free_space
        if fs is None:
            return
        x = ekf.kf.x
        px, py = float(x[0, 0]), float(x[1, 0])
        nx, ny, moved = fs.constrain(px, py, self._prev_xy)
        if moved > 0.0:
            # Projection of the mean onto the constraint (Simon & Chia's estimate projection);
            # the velocity into the wall goes too, or the next prediction walks back into it.
            k = ekf.k
            d = np.array([nx - px, ny - py]) / moved
            v = x[k : k + 2, 0]
            into = float(v @ d)
            if into < 0.0:
                x[k : k + 2, 0] = v - into * d
            x[0, 0], x[1, 0] = nx, ny
            self._count("map_corrected")
        self._map_moved_m = moved
        self._prev_xy = (nx, ny)

    def _fresh(self, t: float) -> dict[str, tuple[float, float, float]]:
        window = max(self.params.epoch_window_s, 0.5)
        return {a: v for a, v in self._recent.items() if t - v[0] <= window}

    def _jump_fix(self, t: float, ekf: RangeEKF) -> Solution | None:
        """A robust fix from the latest range of every anchor when it proves the track wrong."""
        p = self.params
        fresh = self._fresh(t)
        # Every anchor the source is ranging with now (with many anchors the bridge tracks only a
        # few, so "every configured anchor" would never be fresh at once).
        if len(fresh) < 3 or any(a not in fresh for a in self._alive_ids()):
            return None
        if len(fresh) < 4 and not set(fresh) <= self._gated_run:
            # Three anchors cannot name an NLOS range, so one long range could make a wrong fix
            # look consistent. Only when every anchor in turn has disagreed with the track (a
            # reflection affects one link, a wrong track all of them) is the track the suspect.
            return None
        off_prior, off_sigma = ekf.offset_m, self._offset_prior(t)[1]
        sol = self._robust({a: v[1] - ekf.anchor_offset_m(a) for a, v in fresh.items()}, off_prior, off_sigma)
        if sol.ambiguous or sol.residual_m > p.max_residual_m / 2 or not sol.error_m <= p.max_error_m:
            return None
        pos = ekf.position
        dist = math.hypot(sol.x_m - pos[0], sol.y_m - pos[1])
        if dist <= max(p.gate_sigma * ekf.horizontal_sigma_m, p.nlos_gate_m) + sol.error_m:
            return None
        return sol

    def _confirmed_jump(self, t: float, sol: Solution | None) -> Solution | None:
        """A jump fix only when a second one, from none of the same ranges, agrees with it.

        Through walls a reflection (+0.5..3 m) on two links of one round can make a robust fix
        from four anchors look self-consistent far from the truth; two independent rounds
        doing so at the same place are what a real jump (a wrong track, a carried tag) gives.
        """
        if sol is None:
            return None
        fresh = self._fresh(t)
        cand = self._jump_cand
        if cand is not None:
            t0, first, used = cand
            newer = all(fresh[a][0] > used.get(a, -math.inf) for a in fresh)
            if t - t0 <= _JUMP_CONFIRM_S and newer:
                if math.hypot(sol.x_m - first.x_m, sol.y_m - first.y_m) <= max(
                    self.params.nlos_gate_m, first.error_m + sol.error_m
                ):
                    self._jump_cand = None
                    return sol
            elif not newer and t - t0 <= _JUMP_CONFIRM_S:
                return None  # still waiting for a round of new ranges
        self._jump_cand = (t, sol, {a: v[0] for a, v in fresh.items()})
        return None

    def _alive_ids(self) -> list[str]:
        """Anchors heard within the last few rounds of ranges: the ones the source ranges with now."""
        alive_after = self._n_ranges - _ALIVE_ROUNDS * self._round
        return [a.id for a in self.anchors if self._heard_at.get(a.id, -1) >= alive_after]

    def _robust(self, ranges: dict[str, float], off_prior: float, off_sigma: float) -> Solution:
        """The robust fix of the filter's (re)starts; with a floor plan, wall links de-biased.

        Two passes when a map is known: the first fix says which links cross walls, the second
        solves with their expected wall bias removed (it cannot be known before a position is).
        """
        p = self.params

        def solve(rs: dict[str, float]) -> Solution:
            return solve_robust(
                self.anchors,
                rs,
                tag_height_m=self.tag_height_m,
                sigma_m=p.range_sigma_m,
                gate_m=p.nlos_gate_m,
                offset_prior_m=off_prior,
                offset_sigma_m=off_sigma,
            )

        sol = solve(ranges)
        fs = self.free_space
        if fs is None or sol.ambiguous:
            return sol
        x, y, _ = fs.constrain(sol.x_m, sol.y_m)
        fixed = {}
        for a, r in ranges.items():
            an = self._by_id[a]
            wall = fs.wall_m((x, y), a, (an.x_m, an.y_m))
            fixed[a] = r - min(p.wall_bias_m_per_m * wall, p.wall_bias_max_m)
        return solve(fixed) if fixed != ranges else sol

    def _drop_track(self) -> None:
        if self._pf is not None:
            self._pace_mps = self._pf.pace_mps
        ekf = self._ekf
        self._dropped = None
        if ekf is not None and ekf.t is not None:
            pos = ekf.position
            self._dropped = (ekf.t, float(pos[0]), float(pos[1]), ekf.horizontal_sigma_m)
            self._offset_carry = (ekf.t, ekf.offset_m, ekf.offset_sigma_m)
            # the anchors' own offsets belong to the installation too
            self._anchor_carry.update(ekf.anchor_offsets())
        self._ekf = None
        self._pf = None

    def _anchor_priors(self) -> dict[str, tuple[float, float]]:
        """(mean, 1σ) of each anchor's own offset for a new track: what the last track learnt,
        else the prior ``anchor_offset_sigma_m`` (shrunk by what a calibration already removed:
        its per-anchor share λ). Empty when the tunable is 0 (off)."""
        tau = self.params.anchor_offset_sigma_m
        if tau <= 0.0:
            return {}
        lam = {}
        if self.calibration is not None:
            raw = self.calibration.meta.get("lambda", {})
            lam = raw if isinstance(raw, dict) else {}
        out = {}
        for a in self.anchors:
            got = self._anchor_carry.get(a.id)
            if got is None:
                share = lam.get(a.id, 0.0)
                share = float(share) if isinstance(share, int | float) and 0.0 <= share <= 1.0 else 0.0
                got = (0.0, tau * math.sqrt(1.0 - share))
            out[a.id] = got
        return out

    def _offset_prior(self, t: float) -> tuple[float, float]:
        p = self.params
        base = p.calibrated_offset_sigma_m if self.calibration is not None else p.offset_prior_sigma_m
        if self._offset_carry is None:
            return 0.0, base
        t0, b, sb = self._offset_carry
        sigma = math.sqrt(sb**2 + max(t - t0, 0.0) * p.offset_walk_m**2)
        return b, min(max(sigma, 0.02), base) if base > 0 else sigma

    def _try_init(self, t: float) -> RangeEKF | None:
        p = self.params
        fresh = self._fresh(t)
        if len(fresh) < 3:
            return None
        # Wait for every live anchor while they are still arriving: with all of them the robust
        # fix can reject an NLOS range; with three it cannot. An anchor not heard for a while
        # (dead, out of reach) is not waited for, or a bursty source would never start a track.
        waiting = [a for a in self._alive_ids() if a not in fresh]
        if waiting and t - min(v[0] for v in fresh.values()) < p.epoch_window_s:
            return None
        off_prior, off_sigma = self._offset_prior(t)
        own = self._anchor_carry
        sol = self._robust(
            {a: v[1] - own.get(a, (0.0, 0.0))[0] for a, v in fresh.items()}, off_prior, off_sigma
        )
        if sol.ambiguous or sol.residual_m > p.max_residual_m or not sol.error_m <= p.max_error_m:
            # Do not start a track from an inconsistent epoch; the next range brings another.
            self._count("init_rejected")
            return None
        sol = self._after_gap(t, sol)
        return self._start_track(t, sol)

    def _after_gap(self, t: float, sol: Solution) -> Solution:
        """A start after a gap that agrees with where the last track ended continues from there.

        A tag that stood still through the gap (a bursty source that sends one epoch every 2 s,
        a person waiting through an outage) would otherwise start afresh from one epoch every
        time; the two estimates are fused (inverse-variance), the old one's spread grown by
        :data:`_STILL_DIFFUSION_MPS` over the gap. A start that disagrees is a move: it stands.
        """
        last, self._gap_from = self._gap_from, None
        if last is None or not math.isfinite(sol.error_m):
            return sol
        t0, x0, y0, s0 = last
        v_old = s0 * s0 + 2.0 * _STILL_DIFFUSION_MPS**2 * max(t - t0, 0.0)
        v_new = max(sol.error_m, _FUSE_FLOOR_M) ** 2
        if math.hypot(sol.x_m - x0, sol.y_m - y0) > _FUSE_GATE * math.sqrt(v_old + v_new):
            return sol
        w = v_new / (v_old + v_new)  # weight of the old estimate
        self._count("gap_fused")
        self._fused_start = True
        return Solution(
            sol.x_m + w * (x0 - sol.x_m), sol.y_m + w * (y0 - sol.y_m), sol.z_m, sol.anchors,
            sol.residual_m, sol.planar, math.sqrt(v_old * v_new / (v_old + v_new)), sol.offset_m,
            sol.rejected, sol.note, sol.ambiguous,
        )  # fmt: skip

    def _start_track(self, t: float, sol: Solution) -> RangeEKF:
        p = self.params
        off_sigma = self._offset_prior(t)[1]
        if self._z_est is None:
            self._z_est = sol.z_m
        own = self._anchor_priors()
        ekf = RangeEKF(
            planar=self.planar,
            z_m=self._z_est if self.planar else sol.z_m,
            range_sigma_m=p.range_sigma_m,
            accel_sigma_mps2=p.accel_sigma_mps2,
            offset_walk_m=p.offset_walk_m,
            anchor_ids=tuple(own),
        )
        fused, self._fused_start = self._fused_start, False
        ekf.init(
            t,
            sol.xyz,
            # a start fused with the last track may claim the fused spread; a fresh one not
            # less than 0.1 m (one epoch's error estimate is optimistic)
            pos_sigma_m=max(sol.error_m, _FUSE_FLOOR_M if fused else 0.1),
            offset_m=sol.offset_m,
            offset_sigma_m=off_sigma,
            anchor_offsets=own,
        )
        # (Applying the start's own ranges to the anchors' offsets was tried: on the static LIAS
        # recording, one epoch per track, it learns each pose's antenna pattern as the anchors'
        # own and made it worse, 10.06 -> 10.3 cm; the ranges of a moving track are what teach.)
        self._ekf = ekf
        self._count("init")
        now = t
        self._applied_t = {a: now for a in sol.anchors}
        self._last_applied_t = now
        self._outcomes.clear()
        self._innov.clear()
        self._gated_run.clear()
        self._innov.append(sol.residual_m)
        self._prev_xy = None  # a restart may put the tag anywhere: project, do not stop at walls
        self._apply_map(ekf)
        if self._uses_particles():
            self._pf_start(ekf)
        return ekf

    def _mirror_possible(self, pos: np.ndarray, anchors: tuple[str, ...]) -> bool:
        """The anchors lie in one line (in plan) and the fix's mirror image across it is far and allowed.

        Ranges from collinear anchors fit a point and its reflection equally; only the map (a
        mirror inside a wall or off the building) or a short distance to the line settles it.
        """
        if len(anchors) < 2:
            return False
        if anchors not in self._lines:
            self._lines[anchors] = self._line_of(anchors)
        line = self._lines[anchors]
        if line is None:
            return False
        centre, normal = line
        h = float((pos[:2] - centre) @ normal)
        if 2.0 * abs(h) <= _MIRROR_MAX_M:
            return False
        mx, my = pos[0] - 2.0 * h * normal[0], pos[1] - 2.0 * h * normal[1]
        fs = self.free_space
        return fs is None or fs.allowed(float(mx), float(my))

    def _line_of(self, anchors: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray] | None:
        """(centre, unit normal) of the line the anchors lie in (plan, within ``_COLLINEAR_M``), else None."""
        xy = np.array([(self._by_id[a].x_m, self._by_id[a].y_m) for a in anchors])
        centre = xy.mean(axis=0)
        d = xy - centre
        # the line's normal: the direction of least spread of the anchors
        _, vecs = np.linalg.eigh(d.T @ d)
        normal = vecs[:, 0]
        if float(np.max(np.abs(d @ normal))) > _COLLINEAR_M:
            return None
        return centre, normal

    def _filter_fix(
        self,
        t: float,
        note: str,
        *,
        fresh_at: float | None = None,
        at: tuple[float, float, float] | None = None,
    ) -> Fix:
        """The filter's fix at ``t``; anchors count as heard recently as of ``fresh_at`` (default
        ``t``), and ``at`` = (x, y, 1σ) replaces the cloud's (a coasting fix keeps the anchors of
        the ranges before the gap, and is where the cloud's forecast is)."""
        p = self.params
        ekf = self._ekf
        assert ekf is not None
        pos = ekf.position
        err = ekf.horizontal_sigma_m
        if self._pf is not None:
            # The particle cloud's mean and spread are the fix; the EKF is the ranges-only check.
            x, y, err = at if at is not None else (self._pf_xy[0], self._pf_xy[1], self._pf_sigma)
            pos = np.array([x, y, pos[2]])
        ref_t = t if fresh_at is None else fresh_at
        fresh = tuple(sorted(a for a, ta in self._applied_t.items() if ref_t - ta <= p.anchor_stale_s))
        geo = math.inf
        if len(fresh) >= 3:
            # What one epoch of these anchors gives at this point: σ·HDOP with each link's σ,
            # which also grows honestly far outside the anchor hull.
            sig = np.array([max(self._link_sigma.get(a, p.range_sigma_m), p.range_sigma_m) for a in fresh])
            geo = weighted_error_m(
                anchor_array([self._by_id[a] for a in fresh]), pos, sig, planar=self.planar
            )
            if self._pf is None:
                # Range errors are correlated over time (per-anchor bias, a body that stays in
                # the path), so the EKF's covariance shrinks below what the ranges support: it
                # never claims better than one epoch gives. The particle cloud's spread needs no
                # such floor: it is the honest one (simulated lab and clinic trips: real RMS
                # error 0.91 / 0.93 of the median spread, rank correlation with the real error
                # 0.45 / 0.50, where the floored figure was 2-3x the real error and correlated
                # 0.31 / 0.27), and the guide's track and walk detection scale with it.
                err = max(err, geo)
        notes = [note] if note else []
        valid = True
        if len(fresh) < 3:
            valid = False
            notes.append(f"only {len(fresh)} anchor(s) heard recently")
        elif not geo <= p.max_error_m:
            # Anchors that do not pin the position down (four on one corridor's centre line)
            # leave a mirror position as likely as this one, however narrow the cloud looks.
            valid = False
            notes.append(f"weak anchor geometry (one round of ranges: {geo:.2f} m)")
        elif self._pf is not None and len(self._pf_weighed_by) < _PF_SETTLE_ANCHORS:
            # A new cloud is spread around one robust fix, which through walls can be a metre
            # off: the cloud's own answer needs ranges from a few anchors first.
            valid = False
            notes.append("settling after a (re)start")
        elif (
            self._pf is not None
            and t - self._pf_started_t < _PF_YOUNG_S
            and self._pf_sigma > _PF_YOUNG_SIGMA_M
        ):
            # A young cloud still as wide as its start is still sorting out where the robust fix
            # put it, and whether the wearer walks: its mean can be a metre off while its spread
            # (below the floor) looks acceptable (clinic replays: valid fixes 0.6-1.0 m off at a
            # trip's start). Only once it has narrowed is it a fix.
            valid = False
            notes.append("settling after a (re)start")
        elif self._pf is not None and len(self._outcomes) < 2 * self._round and any(self._outcomes):
            # A young track that a range already contradicts may have started from a fix that
            # three anchors (one reflected) put metres off: wait for two clean rounds.
            valid = False
            notes.append("a range disagrees with the new track")
        if self._pf is not None and self._pf_disagrees:
            valid = False
            notes.append("the particle cloud and the ranges-only track disagree")
        if self._mirror_possible(pos, fresh):
            self._mirror_t = t
            valid = False
            notes.append("the anchors heard lie in one line: the position across it is as likely")
        elif t - self._mirror_t < _MIRROR_HOLD_S:
            valid = False
            notes.append("the anchors heard lay in one line a moment ago")
        if not err <= p.max_error_m:
            valid = False
            notes.append(f"uncertain position (error {err:.2f} m)")
        if self._map_moved_m > max(p.max_map_correction_m, 2.0 * err):
            self._map_push_t = t
            valid = False
            notes.append(f"ranges put the tag {self._map_moved_m:.2f} m into a wall or off the map")
        elif t - self._map_push_t < _MAP_PUSH_HOLD_S:
            # One range applied cleanly does not undo a track that the map had to hold back:
            # the fix stays invalid for a moment after the last such push.
            valid = False
            notes.append("ranges recently put the tag into a wall or off the map")
        if sum(self._outcomes) > p.gated_fraction_max * max(len(self._outcomes), self._round):
            valid = False
            notes.append("recent ranges disagree with the track")
        if self.planar and self.tag_height_m is None:
            notes.append("tag height not configured: z estimated below the anchor plane")
        resid = math.sqrt(sum(v * v for v in self._innov) / len(self._innov)) if self._innov else 0.0
        fix = Fix(
            t=t,
            x_m=float(pos[0]),
            y_m=float(pos[1]),
            z_m=float(pos[2]),
            method="filter",
            anchors=fresh,
            residual_m=resid,
            error_m=err,
            valid=valid,
            planar=self.planar,
            note="; ".join(notes),
        )
        return self._remember(fix)
