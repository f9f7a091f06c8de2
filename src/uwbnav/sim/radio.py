"""Simulated UWB two-way ranging from the tag's true position to each anchor.

What it models, per range:

* Gaussian noise ``sigma_m`` and a per-anchor constant offset drawn once per world around
  ``bias_m`` (antenna-delay residue: DW1000 ranges read long until calibrated, HARDWARE.md §1.4);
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
* the schedule: one anchor at a time, round robin, ``rate_hz`` ranges a second in total with
  jitter, as the arduino-dw1000 tag does with four anchors.

What it does not model: clock drift between nodes, multipath fading as a function of frequency,
the received-power-dependent bias of APS011, anchors going down for good.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwbnav.frames import bearing_deg, wrap180
from uwbnav.records import Range
from uwbnav.sim.collision import Occupancy, segment_blocked_m
from uwbnav.tunables import tunable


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


@dataclass(frozen=True, slots=True)
class SimAnchor:
    """An anchor as the radio sees it: id and position."""

    id: str
    x_m: float
    y_m: float
    z_m: float


class Radio:
    """Ranges from a true tag position, on a round-robin schedule.

    Drive it with :meth:`due` (the next scheduled exchange time) and :meth:`measure` (the range
    of the next anchor in turn, or ``None`` when that exchange dropped out).
    """

    def __init__(
        self,
        anchors: Sequence[SimAnchor],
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
        self.counters = {"ranges": 0, "dropouts": 0, "outliers": 0, "nlos": 0, "outages": 0}

    def set_occupancy(self, occupancy: Occupancy) -> None:
        """The world's furniture moved."""
        self.occupancy = occupancy

    def los_blocked_m(
        self, tag_xy: tuple[float, float], anchor: SimAnchor, tag_z_m: float | None = None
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

    def true_range_m(self, tag_xyz: tuple[float, float, float], anchor: SimAnchor) -> float:
        """Euclidean distance tag → anchor."""
        return math.dist(tag_xyz, (anchor.x_m, anchor.y_m, anchor.z_m))

    def sample(
        self, t: float, tag_xyz: tuple[float, float, float], anchor: SimAnchor, body_bearing_deg: float | None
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
        r = self.true_range_m(tag_xyz, anchor) + self.offsets_m[anchor.id]
        blocked = self.los_blocked_m((tag_xyz[0], tag_xyz[1]), anchor, tag_xyz[2])
        gap_db = 3.0 + float(rng.uniform(0.0, 2.0))
        if blocked > 0.0:
            self.counters["nlos"] += 1
            frac = min(1.0, blocked / p.nlos_full_m)
            r += float(rng.exponential(p.nlos_bias_m * frac)) if p.nlos_bias_m > 0 else 0.0
            r += p.nlos_sigma_m * float(rng.standard_normal())
            gap_db += 6.0 + 8.0 * frac
        else:
            r += p.sigma_m * float(rng.standard_normal())
        if body_bearing_deg is not None and p.body_bias_m > 0.0:
            to_anchor = bearing_deg(anchor.x_m - tag_xyz[0], anchor.y_m - tag_xyz[1])
            behind = abs(wrap180(to_anchor - body_bearing_deg)) > 120.0
            if behind:
                r += p.body_bias_m * float(rng.uniform(0.5, 1.5))
                gap_db += 4.0
        if rng.random() < (p.nlos_outlier_p if blocked > 0.0 else p.outlier_p):
            self.counters["outliers"] += 1
            r += float(rng.uniform(0.5, 3.0))
        rssi = -80.0 - 20.0 * math.log10(max(r, 0.3)) + float(rng.normal(0.0, 1.0))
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
        anchor = self.anchors[self._next]
        self._next = (self._next + 1) % len(self.anchors)
        rec = self.sample(t, tag_xyz, anchor, body_bearing_deg)
        jitter = float(self.rng.uniform(-p.jitter_s, p.jitter_s)) if p.jitter_s > 0 else 0.0
        self.next_t = t + max(1e-3, self._period_s + jitter)
        return rec


def sim_anchors(items: Sequence[object]) -> list[SimAnchor]:
    """Anchors from a NavMap's list: ``{"id", "x", "y", "z"}`` dicts or objects with ``x_m``/``y_m``/``z_m``."""
    out = []
    for a in items:
        if isinstance(a, dict):
            out.append(SimAnchor(str(a["id"]), float(a["x"]), float(a["y"]), float(a.get("z", 0.0))))
        else:
            out.append(SimAnchor(str(a.id), float(a.x_m), float(a.y_m), float(a.z_m)))  # type: ignore[attr-defined]
    return out
