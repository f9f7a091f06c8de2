"""Per-anchor range offsets: measured once standing at a known point, subtracted from every range.

A DW1000 link reads long by a near-constant amount (antenna delay; docs/positioning.md), different
for each anchor. Standing still at a surveyed point, ``offset = median(range) − true distance``
per anchor; the median ignores the occasional NLOS range of a recording. File format::

    {"offsets_m": {"A1": 0.182, ...}, "at": [x, y, z], "samples": {"A1": 412, ...},
     "spread_m": {"A1": 0.031, ...}}

Only ``offsets_m`` is read back; the rest documents how the calibration was made.

**What is per anchor and what is not.** A range error measured standing at a point is the
anchor's constant antenna-delay residue *plus* what depends on the pose: the wearer's body
shadowing that anchor at that heading, the tag's antenna pattern. On the LIAS hall (30 poses)
the pose part varies by ~5.5 cm per anchor from pose to pose while the constant per-anchor part
spreads ~5 cm between anchors, so one pose measures the constant part no better than it
measures the pose. The stored offset is therefore the common part (the mean over anchors, which
the filter keeps estimating anyway) plus each anchor's deviation from it *shrunk* by
``λ = τ² / (τ² + σ_pose² / poses)``: with one pose λ ≈ 0.45 of a noisy number, with six poses
(a full turn) λ ≈ 0.8. One pose stores the common part only (see :func:`calibrate_stops`). The
filter keeps estimating the common offset, and each anchor's own offset with a prior shrunk by
λ, and treats the pose part as noise, so a calibration can only move each anchor by what the
data supports.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import CalibrationError
from uwbnav.positioning.anchors import Anchor
from uwbnav.records import Range

#: Fewer ranges per anchor than this cannot give a trustworthy median.
MIN_SAMPLES = 10

#: Offsets larger than this are a wrong --at point or wrong anchor coordinates, not antenna delay:
#: the largest uncalibrated DW1000 offset users report is +75 cm (docs/positioning.md).
MAX_OFFSET_M = 1.0

#: Spread (max − min) of the offsets between anchors beyond which they contradict each other:
#: units of one batch differ by tens of cm at most, so a larger spread is a wrong anchor
#: position. (0.6 m refused correct surveys: six anchors whose residues spread 0.11 m 1σ exceed
#: it in about one room in a hundred; a wrong --at point is caught by its geometry instead.)
MAX_SPREAD_M = 0.8

#: A recording at a point other than --at reads long toward the anchors it is really farther
#: from: the offsets follow the geometry (``g_i · δ`` for the unit vector ``g_i`` from anchor i
#: to the point). Fitted over four or more anchors, a shift beyond this is a wrong point, not
#: antenna delay: the old spread rule caught a wrong point only from ~0.47 m in a four-anchor
#: room, and residues of 0.11 m 1σ reach a fitted 0.5 m only when they are 3σ extremes lined up
#: with the geometry (a six-anchor office room of the simulator: 0.47 m).
MAX_POINT_SHIFT_M = 0.5

#: One anchor's offsets at two stops may differ by this much (the pose part is ~5.5 cm 1σ);
#: more says one of the stops has a wrong point.
MAX_STOP_DISAGREEMENT_M = 0.3

#: Prior spread of the constant per-anchor residue between anchors (1σ, m): LIAS hall, 30 poses.
RESIDUE_SIGMA_M = 0.05
#: Spread of the pose-dependent part (body shadowing, antenna pattern) per anchor and pose (1σ).
POSE_SIGMA_M = 0.055
#: Fewer poses than this calibrate the common offset only (see calibrate_stops).
MIN_POSES = 2
#: Heading sectors (degrees) that count as separate poses when the log carries headings.
POSE_SECTOR_DEG = 60.0


@dataclass(frozen=True)
class Calibration:
    """Per-anchor range offsets in metres (subtract from the measured range)."""

    offsets_m: dict[str, float]
    meta: dict[str, Any] = field(default_factory=dict, compare=False)

    def correct(self, anchor: str, range_m: float) -> float:
        """The range with this anchor's offset removed (anchors without one are unchanged)."""
        return range_m - self.offsets_m.get(anchor, 0.0)

    def mismatches(self, anchor_ids: Iterable[str]) -> list[str]:
        """Human-readable warnings when this calibration was not made for these anchors.

        An anchor without an offset is used uncorrected (its range reads long by the antenna
        delay while the others do not), and offsets for unknown anchors suggest a calibration
        from another installation; both are worth a warning, neither makes a fix impossible.
        """
        ids = list(anchor_ids)
        out = []
        missing = [a for a in ids if a not in self.offsets_m]
        extra = sorted(k for k in self.offsets_m if k not in ids)
        if missing:
            out.append(f"no offset for anchor(s) {', '.join(missing)}: their ranges are used uncorrected")
        if extra:
            out.append(
                f"offsets for anchor(s) {', '.join(extra)} that are not configured: wrong calibration file?"
            )
        return out

    def save(self, path: str | Path) -> None:
        """Write the calibration as JSON."""
        doc = {"offsets_m": {k: round(v, 4) for k, v in self.offsets_m.items()}, **self.meta}
        Path(path).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file; raises :class:`CalibrationError` naming the file and key."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise CalibrationError(f"{p}: no such calibration file") from e
    except json.JSONDecodeError as e:
        raise CalibrationError(f"{p}:{e.lineno}: not valid JSON ({e.msg})") from e
    except (OSError, UnicodeDecodeError) as e:
        raise CalibrationError(f"{p}: cannot read ({e})") from e
    if not isinstance(doc, dict) or not isinstance(doc.get("offsets_m"), dict):
        raise CalibrationError(f"{p}: expected an object with key 'offsets_m' (anchor id -> metres)")
    offsets: dict[str, float] = {}
    for k, v in doc["offsets_m"].items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise CalibrationError(f"{p}: offsets_m.{k} must be a finite number of metres, got {v!r}")
        if abs(v) > MAX_OFFSET_M:
            raise CalibrationError(f"{p}: offsets_m.{k} = {v} m is implausible (limit ±{MAX_OFFSET_M} m)")
        offsets[str(k)] = float(v)
    meta = {k: v for k, v in doc.items() if k != "offsets_m"}
    return Calibration(offsets, meta)


def calibrate(
    anchors: Sequence[Anchor],
    ranges: Iterable[Range],
    at_xyz: Sequence[float],
    *,
    headings_deg: Sequence[float] = (),
) -> Calibration:
    """Per-anchor offsets from ranges recorded standing still at the known point ``at_xyz``.

    Turn slowly on the spot while recording: the wearer's body shadows a different anchor at
    each heading. ``headings_deg`` (map bearings seen during the recording, e.g. the session
    log's heading lines) say how many poses the recording covers; without them it counts as
    one pose, and the per-anchor part is shrunk accordingly (module docstring).

    :raises CalibrationError: see :func:`calibrate_stops`.
    """
    at = _point(at_xyz)
    cal = calibrate_stops(anchors, [(list(ranges), at, _poses(headings_deg))])
    return Calibration(cal.offsets_m, {"at": [round(float(x), 4) for x in at], **cal.meta})


def _check_point(at: np.ndarray, anchor_xyz: dict[str, np.ndarray], medians: dict[str, float]) -> None:
    """Refuse a stop whose offsets say the recording was made somewhere else (see ``MAX_POINT_SHIFT_M``).

    Offsets = a common part + ``g_i · δ`` + per-anchor residues, fitted by least squares over
    the anchors heard; a wrong point when the shift is large and explains most of the offsets'
    spread. Skipped with fewer than four anchors (nothing left to tell a shift from
    residues) or where they cannot fix a horizontal shift (all in one line with the point).
    """
    ids = [a for a in medians if a in anchor_xyz]
    if len(ids) < 4:
        return
    rows = []
    for a in ids:
        d = at - anchor_xyz[a]
        n = float(np.linalg.norm(d))
        if n < 1e-6:
            return
        rows.append([1.0, d[0] / n, d[1] / n])
    g = np.array(rows)
    sv = np.linalg.svd(g[:, 1:], compute_uv=False)
    if sv.min() < 0.3 * math.sqrt(len(ids) / 2.0):
        return  # the anchors see the point from one line: a shift across it is not measurable
    o = np.array([medians[a] for a in ids])
    sol, *_ = np.linalg.lstsq(g, o, rcond=None)
    dx, dy = float(sol[1]), float(sol[2])
    shift = math.hypot(dx, dy)
    # a shift that leaves most of the offsets' spread unexplained is one anchor off (the spread
    # rule's case), not the point
    spread = float(np.sum((o - o.mean()) ** 2))
    explained = 1.0 - float(np.sum((o - g @ sol) ** 2)) / spread if spread > 0 else 0.0
    if shift > MAX_POINT_SHIFT_M and explained >= 0.8:
        raise CalibrationError(
            f"the ranges at ({at[0]:.2f}, {at[1]:.2f}) fit a recording made {shift:.2f} m from it, at about "
            f"({at[0] + dx:.2f}, {at[1] + dy:.2f}) (limit {MAX_POINT_SHIFT_M} m): check the --at point and "
            "the anchor coordinates"
        )


def _poses(headings_deg: Sequence[float]) -> int:
    """How many distinct poses a set of headings covers (sectors of ``POSE_SECTOR_DEG``)."""
    sectors = {int((float(h) % 360.0) // POSE_SECTOR_DEG) for h in headings_deg if math.isfinite(float(h))}
    return max(1, len(sectors))


def _point(xyz: Sequence[float]) -> np.ndarray:
    if len(xyz) != 3 or not all(math.isfinite(float(v)) for v in xyz):
        raise CalibrationError(f"calibration point must be finite (x, y, z), got {tuple(xyz)!r}")
    return np.array([float(v) for v in xyz])


def calibrate_from_points(
    anchors: Sequence[Anchor], samples: Iterable[tuple[Range, Sequence[float]]]
) -> Calibration:
    """Per-anchor offsets from ranges each paired with the known tag position it was taken at.

    The general form of :func:`calibrate`, for surveys over several points (a benchmark truth
    file, a calibration walk along marked spots): each distinct point is one stop and one pose.
    """
    stops: dict[tuple[float, ...], list[Range]] = {}
    for r, xyz in samples:
        key = tuple(round(float(v), 4) for v in xyz)
        stops.setdefault(key, []).append(r)
    return calibrate_stops(anchors, [(rs, _point(k), 1) for k, rs in stops.items()])


def calibrate_stops(
    anchors: Sequence[Anchor], stops: Sequence[tuple[Sequence[Range], Sequence[float], int]]
) -> Calibration:
    """Per-anchor offsets from several stops: ``(ranges, known xyz, poses covered)`` each.

    Per anchor and stop the median range error; per anchor the mean over its stops (weighted by
    poses); then the common part plus each anchor's deviation shrunk by
    ``λ = τ² / (τ² + σ_pose² / poses)``. ``meta`` keeps what was measured (``measured_m``),
    ``lambda`` per anchor and ``expected_gain``: the share of the per-anchor bias variance the
    calibration is expected to remove (λ: the Bayes estimate's risk reduction).

    :raises CalibrationError: an anchor with fewer than ``MIN_SAMPLES`` usable ranges in all,
        an offset beyond ``MAX_OFFSET_M``, offsets spread more than ``MAX_SPREAD_M`` between
        anchors, one anchor's stops disagreeing by more than ``MAX_STOP_DISAGREEMENT_M``, or a
        stop's offsets fitting a recording made more than ``MAX_POINT_SHIFT_M`` from its point;
        each message gives the numbers.
    """
    pos = {a.id: np.array(a.xyz) for a in anchors}
    per_stop: dict[str, list[tuple[float, int, int]]] = {a.id: [] for a in anchors}  # (median, n, poses)
    count = {a.id: 0 for a in anchors}
    mad: dict[str, list[float]] = {a.id: [] for a in anchors}
    stop_medians: list[tuple[np.ndarray, dict[str, float]]] = []
    for ranges, xyz, poses in stops:
        at = _point(xyz)
        errs: dict[str, list[float]] = {}
        for r in ranges:
            if r.anchor in pos and r.is_plausible:
                errs.setdefault(r.anchor, []).append(r.range_m - float(np.linalg.norm(pos[r.anchor] - at)))
        medians: dict[str, float] = {}
        for a, v in errs.items():
            arr = np.array(v)
            med = float(np.median(arr))
            medians[a] = med
            per_stop[a].append((med, len(v), max(1, int(poses))))
            count[a] += len(v)
            mad[a].append(float(np.median(np.abs(arr - med))) * 1.4826)
        stop_medians.append((at, medians))
    short = [f"{k} ({n})" for k, n in count.items() if n < MIN_SAMPLES]
    if short:
        raise CalibrationError(
            f"too few ranges to calibrate anchor(s) {', '.join(short)}; need {MIN_SAMPLES} each"
        )
    measured: dict[str, float] = {}
    poses_of: dict[str, int] = {}
    for a in anchors:
        meds = [m for m, _, _ in per_stop[a.id]]
        if max(meds) - min(meds) > MAX_STOP_DISAGREEMENT_M:
            raise CalibrationError(
                f"anchor {a.id}: the stops disagree by {max(meds) - min(meds):.2f} m "
                f"({', '.join(f'{m:+.2f}' for m in meds)} m; limit {MAX_STOP_DISAGREEMENT_M} m): "
                "one of the points is wrong"
            )
        w = np.array([p for _, _, p in per_stop[a.id]], dtype=float)
        off = float(np.average(meds, weights=w))
        if abs(off) > MAX_OFFSET_M:
            raise CalibrationError(
                f"anchor {a.id}: ranges read {off:+.2f} m from the true distance, more than any DW1000 "
                f"antenna-delay residue (±{MAX_OFFSET_M} m); check the --at point and the anchor coordinates"
            )
        measured[a.id] = off
        poses_of[a.id] = int(w.sum())
    # a wrong point first: its offsets follow the geometry, and the message can say where
    for at, medians in stop_medians:
        _check_point(at, pos, medians)
    spread = max(measured.values()) - min(measured.values())
    if len(measured) > 1 and spread > MAX_SPREAD_M:
        listing = ", ".join(f"{k} {v:+.2f}" for k, v in measured.items())
        raise CalibrationError(
            f"the anchors' offsets contradict each other ({listing} m: spread {spread:.2f} m, limit "
            f"{MAX_SPREAD_M} m); check the --at point and the anchor coordinates"
        )
    common = float(np.mean(list(measured.values())))
    # One pose cannot tell an anchor's residue from that pose's shadowing. On the LIAS hall the
    # Bayes share (λ 0.45) from one pose, tried at each of its 30 poses, lowered the RMSE on the
    # other points by 14 % on average but raised it by 11.5 % at the worst pose (P1 at 0°, the
    # one a user would take first), so one pose calibrates the common part only: never worse.
    lam = {
        k: 0.0
        if poses_of[k] < MIN_POSES
        else RESIDUE_SIGMA_M**2 / (RESIDUE_SIGMA_M**2 + POSE_SIGMA_M**2 / poses_of[k])
        for k in measured
    }
    offsets = {k: common + lam[k] * (v - common) for k, v in measured.items()}
    gain = float(np.mean(list(lam.values())))
    meta = {
        "samples": count,
        "spread_m": {k: round(float(np.mean(v)), 4) for k, v in mad.items()},
        "measured_m": {k: round(v, 4) for k, v in measured.items()},
        "common_m": round(common, 4),
        "poses": poses_of,
        "lambda": {k: round(v, 3) for k, v in lam.items()},
        "expected_gain": round(gain, 3),
    }
    return Calibration(offsets, meta)
