"""``uwbnav bench positioning``: Table II-style accuracy on the real recordings, and solver speed.

For every recording folder (``anchors.json``, ``ranges.jsonl``, ``truth.jsonl``) and every method
(``ls`` = eq. 7, ``robust``, ``filter``): mean / max / RMSE of the horizontal error in cm over
the fixes flagged valid, how many fixes were valid, how many valid fixes were more than 3 m off,
and µs per ``Positioner.update``. Static truth rows give intervals (``t_start``..``t_end``) at a
point; moving truth rows are samples, linearly interpolated, and a fix is only scored where two
truth samples lie within ``truth_gap_s`` of each other. ``lias-static-corners`` is also scored
with a calibration made from its first static point (P1, all its orientations) on the rest.

Data: ``$UWBNAV_BENCH_DATA`` or the repository's ``tests/data``.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.logs.reader import read_log
from uwbnav.positioning import METHODS, Calibration, Positioner, calibrate_from_points, load_anchors
from uwbnav.records import Fix, Range

#: Truth samples further apart than this leave the moment between them unscored (8 Hz GNSS: 0.2 s).
TRUTH_GAP_S = 0.2
#: The "wrong side of the room" threshold of the issue's NLOS target.
FAR_OFF_M = 3.0
#: Ranges scored per recording with --quick.
QUICK_RANGES = 1500


@dataclass
class Truth:
    """Ground truth of one recording: static intervals or a trajectory."""

    intervals: list[tuple[float, float, float, float, str]]  # (t_start, t_end, x, y, point)
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    gap_s: float = TRUTH_GAP_S

    def at(self, t: float) -> tuple[float, float] | None:
        """True (x, y) at time ``t``, or None where the truth does not say."""
        for t0, t1, x, y, _ in self.intervals:
            if t0 <= t <= t1:
                return (x, y)
        if len(self.t) < 2:
            return None
        i = int(np.searchsorted(self.t, t))
        if i == 0 or i >= len(self.t):
            return None
        dt = self.t[i] - self.t[i - 1]
        if dt > self.gap_s or dt <= 0:
            return None
        w = (t - self.t[i - 1]) / dt
        return (
            float(self.x[i - 1] + w * (self.x[i] - self.x[i - 1])),
            float(self.y[i - 1] + w * (self.y[i] - self.y[i - 1])),
        )

    z_static: float = 0.0


def load_truth(path: str | Path, *, gap_s: float = TRUTH_GAP_S) -> Truth:
    """Read ``truth.jsonl``: rows with ``t_start``/``t_end`` are static points, rows with ``t`` samples."""
    intervals: list[tuple[float, float, float, float, str]] = []
    samples: list[tuple[float, float, float]] = []
    z = 0.0
    with Path(path).open(encoding="utf-8") as fh:
        for line in fh:
            if not line.strip():
                continue
            row = json.loads(line)
            if "t_start" in row:
                intervals.append(
                    (row["t_start"], row["t_end"], row["x"], row["y"], str(row.get("point", "")))
                )
                z = float(row.get("z", z))
            else:
                samples.append((row["t"], row["x"], row["y"]))
    samples.sort()
    arr = np.array(samples, dtype=float).reshape(-1, 3)
    tr = Truth(intervals, arr[:, 0], arr[:, 1], arr[:, 2], gap_s)
    tr.z_static = z
    return tr


def error_stats(errors_m: Iterable[float]) -> dict[str, float]:
    """mean / max / RMSE in cm."""
    e = np.asarray(list(errors_m), dtype=float) * 100.0
    if e.size == 0:
        return {"mean_cm": math.nan, "max_cm": math.nan, "rmse_cm": math.nan}
    return {
        "mean_cm": round(float(e.mean()), 2),
        "max_cm": round(float(e.max()), 2),
        "rmse_cm": round(float(np.sqrt(np.mean(e**2))), 2),
    }


def recording_meta(folder: Path) -> dict[str, Any]:
    """The ``meta`` block of a recording's anchors.json (tag height, truth kind, ...)."""
    doc = json.loads((folder / "anchors.json").read_text(encoding="utf-8"))
    return dict(doc.get("meta", {}))


def run_positioner(
    folder: Path,
    method: str,
    *,
    calibration: Calibration | None = None,
    ranges: list[Range] | None = None,
    score_after_s: float = -math.inf,
) -> dict[str, Any]:
    """Replay one recording through a Positioner and score its valid fixes against the truth."""
    anchors = load_anchors(folder / "anchors.json")
    meta = recording_meta(folder)
    tag_h = meta.get("tag_height_m") if meta.get("coplanar_anchors") else None
    truth = load_truth(folder / "truth.jsonl", gap_s=TRUTH_GAP_S)
    if ranges is None:
        ranges = [r for r in read_log(folder / "ranges.jsonl")[0] if isinstance(r, Range)]
    pos = Positioner(anchors, method=method, tag_height_m=tag_h, calibration=calibration)
    fixes: list[Fix] = []
    t0 = time.perf_counter()
    for r in ranges:
        f = pos.update(r)
        if f is not None:
            fixes.append(f)
    elapsed = time.perf_counter() - t0
    errs, all_errs, far = [], [], 0
    for f in fixes:
        if f.t <= score_after_s:
            continue
        g = truth.at(f.t)
        if g is None:
            continue
        e = math.hypot(f.x_m - g[0], f.y_m - g[1])
        all_errs.append(e)
        if f.valid:
            errs.append(e)
            far += e > FAR_OFF_M
    scored_fixes = len(all_errs)
    out = error_stats(errs)
    # The same figures over every fix, valid or not: what a system without a quality flag shows.
    out.update({f"all_{k}": v for k, v in error_stats(all_errs).items()})
    out.update(
        {
            "fixes": scored_fixes,
            "valid": len(errs),
            "valid_pct": round(100.0 * len(errs) / scored_fixes, 1) if scored_fixes else 0.0,
            "valid_far_off": far,
            "us_per_update": round(elapsed / max(len(ranges), 1) * 1e6, 1),
            # ls/robust solve once per epoch: the cost of one solve is the time per fix.
            "us_per_fix": round(elapsed / max(len(fixes), 1) * 1e6, 1),
        }
    )
    return out


def first_point_calibration(folder: Path, ranges: list[Range]) -> tuple[Calibration, float]:
    """Calibration from the first static point (every orientation recorded there) and its end time."""
    truth = load_truth(folder / "truth.jsonl")
    first = truth.intervals[0][4].split("_")[0]
    rows = [iv for iv in truth.intervals if iv[4].split("_")[0] == first]
    t_end = max(iv[1] for iv in rows)

    def at(t: float):
        for t0, t1, x, y, _ in rows:
            if t0 <= t <= t1:
                return (x, y, truth.z_static)
        return None

    samples = [(r, p) for r in ranges if (p := at(r.t)) is not None]
    return calibrate_from_points(load_anchors(folder / "anchors.json"), samples), t_end


def data_root() -> Path:
    """Where the recordings are: ``$UWBNAV_BENCH_DATA`` or the repository's tests/data."""
    env = os.environ.get("UWBNAV_BENCH_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "tests" / "data"


#: Simulated trips per bundled map in ``bench positioning`` (``--quick``: 2): seeds 0..N−1.
SIM_TRIPS = 6
#: Scripted walks (positioning alone, sim/fix_quality.py) per bundled map (``--quick``: 2).
SIM_WALKS = 6


def sim_fix_quality(map_name: str, trips: int, seed0: int = 0) -> dict[str, Any]:
    """Coverage and fix error of whole simulated trips (``run_trial``, the daemon's own code).

    The trips run with today's guidance until arrival, collision or timeout; fix quality is
    measured over whatever they walked (:func:`uwbnav.sim.fix_quality.fix_quality`).
    """
    from uwbnav.sim.fix_quality import fix_quality
    from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

    path = str(bundled_map(map_name))
    t0 = time.perf_counter()
    results = [run_trial(TrialSpec(seed0 + i, path)) for i in range(trips)]
    out = fix_quality(results)
    out["seeds"] = f"{seed0}..{seed0 + trips - 1}"
    out["outcomes"] = [r.outcome for r in results]
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    return out


def sim_walks(map_name: str, walks: int, seed0: int = 0) -> dict[str, Any]:
    """Fix quality of scripted walks and the time of one ``Positioner.update`` on them (ms).

    Scripted walks (:func:`uwbnav.sim.fix_quality.scripted_walk`) run the daemon's Positioner on
    the sim radio along planned routes, with the sim IMU's headings: no guidance, so the work
    per update is the same whatever guidance does. The update times are wall-clock on this
    machine (the range-update budget of issue 13: ≤ 1 ms median).
    """
    from uwbnav.sim.fix_quality import fix_quality, scripted_walk

    t0 = time.perf_counter()
    res = [scripted_walk(map_name, seed0 + i) for i in range(walks)]
    out = fix_quality(res)
    ms = np.concatenate([np.asarray(r.update_s, dtype=float) for r in res]) * 1e3
    out["seeds"] = f"{seed0}..{seed0 + walks - 1}"
    out["update_ms_median"] = round(float(np.median(ms)), 3) if ms.size else math.nan
    out["update_ms_p90"] = round(float(np.percentile(ms, 90)), 3) if ms.size else math.nan
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    return out


def run(quick: bool = False) -> dict[str, Any]:
    """All figures, keyed ``<recording>.<method>.<figure>``, plus ``sim.<map>`` fix quality.

    ``sim.<map>.trips``: whole simulated trips (guidance included); ``sim.<map>.walks``:
    scripted walks (positioning alone) with the time per range update; every bundled map.
    """
    from uwbnav.planning.mapfile import bundled_map_names

    root = data_root()
    folders = sorted(
        p for p in root.iterdir() if (p / "ranges.jsonl").is_file() and (p / "truth.jsonl").is_file()
    )
    if not folders:
        raise FileNotFoundError(f"no recordings (anchors.json + ranges.jsonl + truth.jsonl) under {root}")
    out: dict[str, Any] = {}
    for folder in folders:
        ranges = [r for r in read_log(folder / "ranges.jsonl")[0] if isinstance(r, Range)]
        if quick:
            ranges = ranges[:QUICK_RANGES]
        res: dict[str, Any] = {m: run_positioner(folder, m, ranges=ranges) for m in METHODS}
        if load_truth(folder / "truth.jsonl").intervals and not quick:
            cal, t_end = first_point_calibration(folder, ranges)
            res["calibrated_first_point"] = {
                m: run_positioner(folder, m, calibration=cal, ranges=ranges, score_after_s=t_end)
                for m in METHODS
            }
            res["calibrated_first_point"]["offsets_m"] = {k: round(v, 3) for k, v in cal.offsets_m.items()}
        out[folder.name] = res
    out["sim"] = {
        m: {
            "trips": sim_fix_quality(m, 2 if quick else SIM_TRIPS),
            "walks": sim_walks(m, 2 if quick else SIM_WALKS),
        }
        for m in bundled_map_names()
    }
    return out
