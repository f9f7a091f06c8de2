"""Simulated UWB two-way ranging from the tag's true position to each anchor.

What it models, per range:

* Gaussian noise ``sigma_m`` and a per-anchor constant offset drawn once per world around
  ``bias_m`` (antenna-delay residue: DW1000 ranges read long until calibrated, docs/positioning.md);
* NLOS: when the line from tag to anchor passes through solid cells below their top (walls are
  full height; with a layout, furniture has a height by kind, so a helmet tag sees over tables
  but not past a tall cabinet; without one every solid cell is a wall), the first path is
  attenuated or blocked, so the range reads *long*: an extra positive bias (exponential, mean
  ``nlos_bias_m`` growing with the crossed length up to ``nlos_full_m``) and heavier noise
  ``nlos_sigma_m``; the first-path power gap widens too, which the record's ``fp_power_dbm``
  carries for NLOS detectors;
* the wearer's own head: an anchor behind the user reads a little long (``body_bias_m``);
* dropouts (a range that never arrives), outliers (a reflection timed: +0.5…3 m; rare in line of
  sight, less rare behind furniture), and rare
  outages where every anchor goes silent for a second or two (someone stands next to the user);
* reach: a link budget. Free-space loss ``20·log10(d)`` plus ``wall_loss_db_per_m`` per metre
  of full-height wall on the line (6 dB for a 0.2 m wall) and ``furniture_loss_db_per_m`` through
  what stands lower; an anchor whose loss exceeds ``link_budget_db`` does not answer. The range
  noise grows once the loss passes ``noise_ref_db`` (a weak first path is timed less precisely);
* the tag firmware's short device list (``selection``):

  - ``"dw1000"`` (arduino-dw1000 ``DW1000Ranging``, the default): at most ``max_devices`` (4)
    anchors. Every ``blink_period_s`` the tag blinks; anchors in reach that are not yet in the
    list answer and are added while there is room (the strongest first: a weak answer is the
    one lost when replies collide). A device that has not answered for ``inactive_s`` is
    deleted (``delete inactive device``), which frees its slot at the next blink. So the list
    is sticky: an anchor behind the wearer stays in it for as long as it still answers;
  - ``"pans"`` (DWM1001 PANS): every ``pans_update_s`` the 4 strongest anchors in reach;
  - ``"all"``: every anchor in turn, whatever its reach (the model before device lists).

  With ``accept_requests`` (the bridge option of docs/positioning.md), a list the host sends
  (:meth:`Radio.request`) replaces the device list at once, as far as those anchors answer;
* the schedule: one exchange at a time, round robin over the device list, ``rate_hz`` exchanges a
  second in total with jitter, as the arduino-dw1000 tag does with four anchors.

What it does not model: clock drift between nodes, multipath fading as a function of frequency,
the received-power-dependent bias of APS011, anchors going down for good, reply collisions
beyond the order of discovery.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.frames import bearing_deg, wrap180
from uwbnav.records import Range
from uwbnav.sim.collision import WALL_HEIGHT_M, Occupancy, segment_blocked_m
from uwbnav.tunables import tunable

#: Thickness of an ordinary interior wall: a crossing longer than this (a grazing ray) costs no
#: more signal than one wall.
_WALL_M = 0.2


@dataclass(frozen=True)
class RadioParams:
    """Every knob of the radio model; defaults calibrated on the paper's Table II (docs/simulation.md)."""

    sigma_m: float = tunable(0.045, "m", 0.0, 1.0, "LOS range noise; with bias_spread_m reproduces Table II")
    bias_m: float = tunable(0.06, "m", -0.5, 1.0, "mean constant range offset (antenna delay residue)")
    bias_spread_m: float = tunable(0.11, "m", 0.0, 0.5, "per-anchor spread of the constant offset")
    nlos_bias_m: float = tunable(0.25, "m", 0.0, 3.0, "mean extra range through a fully blocking obstacle")
    nlos_full_m: float = tunable(0.5, "m", 0.01, 5.0, "crossed obstacle length giving the full NLOS bias")
    nlos_sigma_m: float = tunable(0.12, "m", 0.0, 1.0, "range noise when the line of sight is blocked")
    anchor_clearance_m: float = tunable(
        0.3, "m", 0.0, 2.0, "wall cells this close to an anchor do not block it"
    )
    shell_m: float = tunable(
        0.15, "m", 0.0, 2.0, "cells this close to the map's edge (outer walls, anchors on them) do not block"
    )
    body_bias_m: float = tunable(0.05, "m", 0.0, 1.0, "extra range when the anchor is behind the user's head")
    dropout_p: float = tunable(0.03, "", 0.0, 1.0, "probability a scheduled range never arrives")
    outlier_p: float = tunable(
        0.0, "", 0.0, 1.0, "probability of a gross outlier (+0.5..3 m) in line of sight"
    )
    nlos_outlier_p: float = tunable(
        0.03, "", 0.0, 1.0, "same when the first path is blocked (a reflection timed)"
    )
    outage_rate_hz: float = tunable(0.005, "1/s", 0.0, 1.0, "rate of total outages (all anchors silent)")
    outage_s: float = tunable(1.5, "s", 0.0, 30.0, "mean duration of a total outage")
    rate_hz: float = tunable(8.0, "Hz", 1.0, 100.0, "ranges per second over all anchors (one at a time)")
    jitter_s: float = tunable(0.01, "s", 0.0, 0.1, "timing jitter of each ranging exchange")
    selection: str = "dw1000"  # the tag firmware's device list: "dw1000" | "pans" | "all"
    max_devices: int = tunable(4, "", 1, 64, "device list length (DW1000Ranging MAX_DEVICES, PANS: 4)")
    link_budget_db: float = tunable(
        40.0,
        "dB",
        0.0,
        100.0,
        "loss beyond 1 m an exchange survives: 100 m in line of sight (DW1000 at 110 kb/s: −41.3 dBm/MHz "
        "out, ~−106 dBm sensitivity, 49 dB at 1 m; users report ~100 m outdoors)",
    )
    wall_loss_db_per_m: float = tunable(
        25.0,
        "dB/m",
        0.0,
        500.0,
        "through full-height walls, per metre up to one 0.2 m wall per crossing: 5 dB for a plasterboard "
        "partition at 6.5 GHz (brick ~10, concrete 15–25)",
    )
    furniture_loss_db_per_m: float = tunable(5.0, "dB/m", 0.0, 500.0, "through furniture below the ceiling")
    noise_ref_db: float = tunable(
        26.0,
        "dB",
        0.0,
        100.0,
        "loss (20 m of free space) beyond which the range noise grows, to ×1.5 at the link budget",
    )
    blink_period_s: float = tunable(1.0, "s", 0.05, 10.0, "dw1000: discovery blink period of the tag")
    inactive_s: float = tunable(
        2.0,
        "s",
        0.1,
        10.0,
        "dw1000: a device silent this long is deleted; DW1000Ranging's 1 s is ~6 missed polls at its "
        "6 Hz per device, which at this model's 2 Hz per device (8 Hz over 4) is ~3 s: 2 s keeps it brisk",
    )
    pans_update_s: float = tunable(1.0, "s", 0.1, 10.0, "pans: how often the 4 best anchors are re-picked")
    accept_requests: bool = True  # the bridge honours the host's anchor list (docs/positioning.md)


class Radio:
    """Ranges from a true tag position, on a round-robin schedule.

    Drive it with :meth:`due` (the next scheduled exchange time) and :meth:`measure` (the range
    of the next anchor in turn, or ``None`` when that exchange dropped out).
    """

    def __init__(
        self,
        anchors: Sequence[Anchor],
        occupancy: Occupancy,
        params: RadioParams,
        rng: np.random.Generator,
        *,
        t0: float = 0.0,
    ) -> None:
        if not anchors:
            raise ValueError("the radio needs at least one anchor")
        self.anchors = list(anchors)
        self.occupancy = occupancy
        self.params = params
        self.rng = rng
        self.offsets_m = {
            a.id: float(params.bias_m + params.bias_spread_m * rng.standard_normal()) for a in anchors
        }
        self._next = 0
        self._period_s = 1.0 / params.rate_hz
        self.next_t = t0 + float(rng.uniform(0.0, self._period_s))
        self._outage_until = -math.inf
        self.counters = {
            "ranges": 0, "dropouts": 0, "outliers": 0, "nlos": 0, "outages": 0,
            "out_of_reach": 0, "handovers": 0,
        }  # fmt: skip
        self._order = {a.id: i for i, a in enumerate(self.anchors)}
        self._by_id = {a.id: a for a in self.anchors}
        #: the tag firmware's device list (anchor ids), in polling order
        self.devices: list[str] = [] if params.selection != "all" else [a.id for a in self.anchors]
        self._answered: dict[str, float] = {}  # device -> time of its last answer
        self._next_pick = -math.inf  # next blink (dw1000) or re-pick (pans)
        self._requested: tuple[str, ...] | None = None
        self._request_new = False
        self._loss_cache: dict[tuple[int, int, str], tuple[float, float]] = {}

    def set_occupancy(self, occupancy: Occupancy) -> None:
        """The world's furniture moved."""
        self.occupancy = occupancy
        self._loss_cache.clear()

    # ---- reach and the device list -------------------------------------------------------------
    def link_loss_db(self, tag_xy: tuple[float, float], anchor: Anchor, tag_z_m: float) -> float:
        """Loss of the link beyond 1 m, dB: free space plus walls and furniture on the line.

        Cached per (tag cell, anchor): within a 0.1 m cell the loss changes by a fraction of a dB.
        """
        occ = self.occupancy
        r, c = occ.cell_of(*tag_xy)
        key = (r, c, anchor.id)
        got = self._loss_cache.get(key)
        if got is None:
            got = self._wall_furniture_m(tag_xy, anchor, tag_z_m)
            if len(self._loss_cache) > 100_000:
                self._loss_cache.clear()
            self._loss_cache[key] = got
        wall_m, furn_m = got
        d = math.dist((tag_xy[0], tag_xy[1], tag_z_m), (anchor.x_m, anchor.y_m, anchor.z_m))
        p = self.params
        return (
            20.0 * math.log10(max(d, 1.0))
            + p.wall_loss_db_per_m * wall_m
            + p.furniture_loss_db_per_m * furn_m
        )

    def _wall_furniture_m(
        self, tag_xy: tuple[float, float], anchor: Anchor, tag_z_m: float
    ) -> tuple[float, float]:
        """(wall loss in 0.2 m-wall equivalents, furniture metres) on the line of sight.

        A wall costs its loss once per wall crossed, by thickness up to 0.2 m: a ray that grazes
        along a wall for a metre does not lose a metre of wall's worth (the signal goes round).
        """
        total = self.los_blocked_m(tag_xy, anchor, tag_z_m)
        occ = self.occupancy
        if total == 0.0:
            return (0.0, 0.0)
        p = self.params
        ax, ay = anchor.x_m, anchor.y_m
        dx, dy = ax - tag_xy[0], ay - tag_xy[1]
        d = math.hypot(dx, dy)
        keep = max(0.0, d - p.anchor_clearance_m)
        n = max(2, int(keep / (occ.resolution_m / 5.0)))
        s = (np.arange(n) + 0.5) / n * (keep / d)
        xs, ys = tag_xy[0] + s * dx, tag_xy[1] + s * dy
        rows = np.floor((ys - occ.origin_xy[1]) / occ.resolution_m).astype(int)
        cols = np.floor((xs - occ.origin_xy[0]) / occ.resolution_m).astype(int)
        nr, nc = occ.shape
        x0, x1, y0, y1 = occ.extent_m
        sh = p.shell_m
        inside = (rows >= 0) & (rows < nr) & (cols >= 0) & (cols < nc)
        inside &= (xs > x0 + sh) & (xs < x1 - sh) & (ys > y0 + sh) & (ys < y1 - sh)
        wall = np.zeros(n, dtype=bool)
        if occ.height_m is None:
            wall[inside] = occ.blocked[rows[inside], cols[inside]]
        else:
            wall[inside] = occ.height_m[rows[inside], cols[inside]] >= WALL_HEIGHT_M
        step = keep / n
        # per run of wall samples: its length, capped at one ordinary wall's thickness
        edges = np.flatnonzero(np.diff(np.concatenate(([0], wall.astype(np.int8), [0]))))
        runs = (edges[1::2] - edges[::2]) * step
        wall_equiv = float(np.minimum(runs, _WALL_M).sum())
        wall_len = float(runs.sum())
        return (wall_equiv, max(0.0, total - wall_len))

    def in_reach(self, tag_xyz: tuple[float, float, float], anchor: Anchor) -> bool:
        """True when an exchange with this anchor can succeed (the link budget holds)."""
        return self.link_loss_db((tag_xyz[0], tag_xyz[1]), anchor, tag_xyz[2]) <= self.params.link_budget_db

    def request(self, anchor_ids: Sequence[str]) -> None:
        """The host asks the bridge to range with these anchors (best first).

        Ignored unless the firmware accepts requests (``accept_requests``) and the selection is
        ``"dw1000"``; unknown ids are dropped. Takes effect at the next exchange.
        """
        p = self.params
        if not p.accept_requests or p.selection != "dw1000":
            return
        ids = tuple(a for a in anchor_ids if a in self._by_id)[: p.max_devices]
        if ids and ids != self._requested:
            self._requested = ids
            self._request_new = True

    def _set_devices(self, ids: list[str]) -> None:
        if ids != self.devices:
            if self.devices:
                self.counters["handovers"] += len(set(ids) - set(self.devices))
            self.devices = ids
            self._next = self._next % len(ids) if ids else 0

    def _update_devices(self, t: float, tag_xyz: tuple[float, float, float]) -> None:
        """The firmware's list management before the exchange at ``t``."""
        p = self.params
        if p.selection == "all":
            return
        power = {a.id: -self.link_loss_db((tag_xyz[0], tag_xyz[1]), a, tag_xyz[2]) for a in self.anchors}
        reach = {a for a, pw in power.items() if -pw <= p.link_budget_db}
        if p.selection == "pans":
            if t >= self._next_pick:
                self._next_pick = t + p.pans_update_s
                best = sorted(reach, key=lambda a: -power[a])[: p.max_devices]
                self._set_devices(sorted(best, key=self._order.__getitem__))
            return
        # dw1000: delete devices that stopped answering (DW1000Ranging INACTIVITY_TIME).
        keep = [a for a in self.devices if t - self._answered.get(a, t) <= p.inactive_s]
        wanted = [a for a in self._requested if a in reach] if self._requested is not None else []
        if self._request_new and wanted:
            # The bridge option: the host's list replaces the firmware's at once.
            self._request_new = False
            for a in wanted:
                if a not in self.devices:
                    self._answered[a] = t
            # Polled in the configured order: the order of a poll round changes nothing physical.
            keep = sorted(wanted, key=self._order.__getitem__)
        if t >= self._next_pick:
            self._next_pick = t + p.blink_period_s
            free = p.max_devices - len(keep)
            new = [a.id for a in self.anchors if a.id in reach and a.id not in keep]
            if free > 0 and new:
                # Requested anchors first (the host's list stands), then the strongest answers.
                new.sort(key=lambda a: (a not in wanted, -power[a]))
                if len(new) > free:
                    new = new[:free]
                for a in new:
                    self._answered[a] = t
                keep = sorted([*keep, *new], key=self._order.__getitem__)
        self._set_devices(keep)

    def los_blocked_m(
        self, tag_xy: tuple[float, float], anchor: Anchor, tag_z_m: float | None = None
    ) -> float:
        """Length of the tag→anchor floor-plan line crossing solid cells, near-anchor wall excluded."""
        ax, ay = anchor.x_m, anchor.y_m
        dx, dy = ax - tag_xy[0], ay - tag_xy[1]
        d = math.hypot(dx, dy)
        keep = max(0.0, d - self.params.anchor_clearance_m)
        if keep <= 0.0:
            return 0.0
        end = (tag_xy[0] + dx * keep / d, tag_xy[1] + dy * keep / d)
        z_end = None if tag_z_m is None else tag_z_m + (anchor.z_m - tag_z_m) * keep / d
        return segment_blocked_m(
            self.occupancy, tag_xy, end, shell_m=self.params.shell_m, z0_m=tag_z_m, z1_m=z_end
        )

    def true_range_m(self, tag_xyz: tuple[float, float, float], anchor: Anchor) -> float:
        """Euclidean distance tag → anchor."""
        return math.dist(tag_xyz, (anchor.x_m, anchor.y_m, anchor.z_m))

    def sample(
        self, t: float, tag_xyz: tuple[float, float, float], anchor: Anchor, body_bearing_deg: float | None
    ) -> Range | None:
        """One range to ``anchor`` at time ``t`` (``None`` = dropped); no schedule involved."""
        p = self.params
        rng = self.rng
        self.counters["ranges"] += 1
        if t < self._outage_until:
            self.counters["dropouts"] += 1
            return None
        if rng.random() < p.dropout_p:
            self.counters["dropouts"] += 1
            return None
        loss = self.link_loss_db((tag_xyz[0], tag_xyz[1]), anchor, tag_xyz[2])
        if loss > p.link_budget_db:
            self.counters["out_of_reach"] += 1
            return None
        r = self.true_range_m(tag_xyz, anchor) + self.offsets_m[anchor.id]
        blocked = self.los_blocked_m((tag_xyz[0], tag_xyz[1]), anchor, tag_xyz[2])
        # A weak first path is timed less precisely: up to ×1.5 noise at the edge of reach.
        span = max(p.link_budget_db - p.noise_ref_db, 1e-6)
        weak = 1.0 + 0.5 * min(1.0, max(0.0, loss - p.noise_ref_db) / span)
        gap_db = 3.0 + float(rng.uniform(0.0, 2.0))
        if blocked > 0.0:
            self.counters["nlos"] += 1
            frac = min(1.0, blocked / p.nlos_full_m)
            r += float(rng.exponential(p.nlos_bias_m * frac)) if p.nlos_bias_m > 0 else 0.0
            r += p.nlos_sigma_m * weak * float(rng.standard_normal())
            gap_db += 6.0 + 8.0 * frac
        else:
            r += p.sigma_m * weak * float(rng.standard_normal())
        if body_bearing_deg is not None and p.body_bias_m > 0.0:
            to_anchor = bearing_deg(anchor.x_m - tag_xyz[0], anchor.y_m - tag_xyz[1])
            behind = abs(wrap180(to_anchor - body_bearing_deg)) > 120.0
            if behind:
                r += p.body_bias_m * float(rng.uniform(0.5, 1.5))
                gap_db += 4.0
        if rng.random() < (p.nlos_outlier_p if blocked > 0.0 else p.outlier_p):
            self.counters["outliers"] += 1
            r += float(rng.uniform(0.5, 3.0))
        extra_db = loss - 20.0 * math.log10(max(self.true_range_m(tag_xyz, anchor), 1.0))
        rssi = -80.0 - 20.0 * math.log10(max(r, 0.3)) - extra_db + float(rng.normal(0.0, 1.0))
        return Range(
            t=t,
            anchor=anchor.id,
            range_m=round(max(r, 0.0), 4),
            rssi_dbm=round(rssi, 1),
            fp_power_dbm=round(rssi - gap_db, 1),
        )

    def measure(
        self, tag_xyz: tuple[float, float, float], body_bearing_deg: float | None = None
    ) -> Range | None:
        """The scheduled exchange due at :attr:`next_t`: the next anchor's range (or ``None``); advances the schedule."""
        p = self.params
        t = self.next_t
        # Poisson outages: per exchange the chance is rate × period.
        if (
            p.outage_rate_hz > 0.0
            and t >= self._outage_until
            and self.rng.random() < p.outage_rate_hz * self._period_s
        ):
            self.counters["outages"] += 1
            self._outage_until = t + float(self.rng.exponential(p.outage_s))
        self._update_devices(t, tag_xyz)
        rec: Range | None = None
        if self.devices:
            anchor = self._by_id[self.devices[self._next % len(self.devices)]]
            self._next = (self._next + 1) % len(self.devices)
            rec = self.sample(t, tag_xyz, anchor, body_bearing_deg)
            if rec is not None:
                self._answered[anchor.id] = t
        else:
            self.counters["out_of_reach"] += 1  # a blink nobody answered
        jitter = float(self.rng.uniform(-p.jitter_s, p.jitter_s)) if p.jitter_s > 0 else 0.0
        self.next_t = t + max(1e-3, self._period_s + jitter)
        return rec
