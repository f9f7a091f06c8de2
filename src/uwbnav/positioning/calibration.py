"""Per-anchor range offsets: measured once standing at a known point, subtracted from every range.

A DW1000 link reads long by a near-constant amount (antenna delay; HARDWARE.md §1.4), different
for each anchor. Standing still at a surveyed point, ``offset = median(range) − true distance``
per anchor; the median ignores the occasional NLOS range of a recording. File format::

    {"offsets_m": {"A1": 0.182, ...}, "at": [x, y, z], "samples": {"A1": 412, ...},
     "spread_m": {"A1": 0.031, ...}}

Only ``offsets_m`` is read back; the rest documents how the calibration was made.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import CalibrationError
from uwbnav.positioning.anchors import Anchor
from uwbnav.records import Range

#: Fewer ranges per anchor than this cannot give a trustworthy median.
MIN_SAMPLES = 10

#: Offsets larger than this are a wrong --at point or wrong anchor coordinates, not antenna delay.
MAX_OFFSET_M = 1.5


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


def calibrate(anchors: Sequence[Anchor], ranges: Iterable[Range], at_xyz: Sequence[float]) -> Calibration:
    """Per-anchor offsets from ranges recorded standing still at the known point ``at_xyz``.

    Turn slowly on the spot while recording: the wearer's body shadows a different anchor at
    each heading, and the median over a full turn averages that out.

    :raises CalibrationError: an anchor with fewer than ``MIN_SAMPLES`` usable ranges, or an
        offset beyond ``MAX_OFFSET_M`` (a wrong point or wrong anchor coordinates).
    """
    at = _point(at_xyz)
    cal = calibrate_from_points(anchors, ((r, at) for r in ranges))
    return Calibration(cal.offsets_m, {"at": [round(float(x), 4) for x in at], **cal.meta})


def _point(xyz: Sequence[float]) -> np.ndarray:
    if len(xyz) != 3 or not all(math.isfinite(float(v)) for v in xyz):
        raise CalibrationError(f"calibration point must be finite (x, y, z), got {tuple(xyz)!r}")
    return np.array([float(v) for v in xyz])


def calibrate_from_points(
    anchors: Sequence[Anchor], samples: Iterable[tuple[Range, Sequence[float]]]
) -> Calibration:
    """Per-anchor offsets from ranges each paired with the known tag position it was taken at.

    The general form of :func:`calibrate`, for surveys over several points (a benchmark truth
    file, a calibration walk along marked spots).
    """
    errs: dict[str, list[float]] = {a.id: [] for a in anchors}
    pos = {a.id: np.array(a.xyz) for a in anchors}
    for r, xyz in samples:
        if r.anchor in errs and r.is_plausible:
            errs[r.anchor].append(r.range_m - float(np.linalg.norm(pos[r.anchor] - _point(xyz))))
    short = [f"{k} ({len(v)})" for k, v in errs.items() if len(v) < MIN_SAMPLES]
    if short:
        raise CalibrationError(
            f"too few ranges to calibrate anchor(s) {', '.join(short)}; need {MIN_SAMPLES} each"
        )
    offsets: dict[str, float] = {}
    spread: dict[str, float] = {}
    for a in anchors:
        v = np.array(errs[a.id])
        off = float(np.median(v))
        if abs(off) > MAX_OFFSET_M:
            raise CalibrationError(
                f"anchor {a.id}: ranges read {off:+.2f} m from the true distance; "
                "check the --at point and the anchor coordinates"
            )
        offsets[a.id] = off
        spread[a.id] = round(float(np.median(np.abs(v - off))) * 1.4826, 4)
    return Calibration(offsets, {"samples": {k: len(v) for k, v in errs.items()}, "spread_m": spread})


def offsets_for(calibration: Calibration | None, anchor_ids: Iterable[str]) -> Mapping[str, float]:
    """The offset of each anchor (0 where the calibration has none)."""
    if calibration is None:
        return {a: 0.0 for a in anchor_ids}
    return {a: calibration.offsets_m.get(a, 0.0) for a in anchor_ids}
