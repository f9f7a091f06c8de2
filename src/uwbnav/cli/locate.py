"""``uwbnav locate``: position fixes from a range log, one JSON line per fix on stdout (docs/formats.md)."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from uwbnav.errors import AnchorError, LogFormatError
from uwbnav.logs.reader import LogReport, iter_log
from uwbnav.positioning import METHODS, Positioner, load_anchors, load_calibration
from uwbnav.records import Range

log = logging.getLogger("uwbnav.locate")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("locate")
    p.add_argument("--anchors", required=True, metavar="A.json", help="anchors.json (docs/formats.md)")
    p.add_argument("ranges", metavar="RANGES.jsonl", help="range or session log")
    p.add_argument("--method", choices=METHODS, default="filter", help="solver (default: filter)")
    p.add_argument(
        "--tag-height", type=float, default=None, metavar="Z", help="tag height in metres (2-D solve)"
    )
    p.add_argument("--calibration", default=None, metavar="CALIB.json", help="per-anchor range offsets")
    p.add_argument("--valid-only", action="store_true", help="print only fixes flagged valid")
    p.add_argument(
        "--json", action="store_true", help="JSON Lines output (the default; accepted for symmetry)"
    )
    p.set_defaults(func=run)


#: Plausible tag heights above the floor (a tag on a helmet, a trolley, a hand).
TAG_HEIGHT_RANGE_M = (0.0, 3.0)


def run(args: argparse.Namespace) -> int:
    """Replay the log through a Positioner and print each fix."""
    if args.tag_height is not None:
        lo, hi = TAG_HEIGHT_RANGE_M
        if not (math.isfinite(args.tag_height) and lo <= args.tag_height <= hi):
            raise AnchorError(
                f"--tag-height {args.tag_height}: must be a height of {lo}..{hi} m above the floor"
            )
    anchors = load_anchors(args.anchors)
    calib = load_calibration(args.calibration) if args.calibration else None
    if calib is not None:
        for msg in calib.mismatches(a.id for a in anchors):
            log.warning("%s: %s", args.calibration, msg)
    pos = Positioner(anchors, method=args.method, tag_height_m=args.tag_height, calibration=calib)
    known = {a.id for a in anchors}
    unknown: dict[str, int] = {}
    report = LogReport(args.ranges)
    out = sys.stdout
    n_fix = n_known = n_back = 0
    t_prev: float | None = None
    for rec in iter_log(args.ranges, report=report, warn=lambda m: log.warning("%s", m)):
        if not isinstance(rec, Range):
            continue
        if t_prev is not None and rec.t < t_prev:
            # Logs are in time order (docs/formats.md): a step back is a merged or restarted log.
            if n_back == 0:
                log.warning(
                    "%s: time runs backwards at t=%s (after t=%s); such ranges are skipped, or the "
                    "positioner restarts when the step is large",
                    args.ranges,
                    rec.t,
                    t_prev,
                )
            n_back += 1
        t_prev = rec.t if t_prev is None else max(t_prev, rec.t)
        if rec.anchor in known:
            n_known += 1
        else:
            unknown[rec.anchor] = unknown.get(rec.anchor, 0) + 1
        fix = pos.update(rec)
        if fix is None or (args.valid_only and not fix.valid):
            continue
        out.write(json.dumps(fix.to_dict()) + "\n")
        n_fix += 1
    if report.records == 0:
        raise LogFormatError(f"{args.ranges}: no readable range lines")
    if unknown:
        ids = ", ".join(f"{k} ({v})" for k, v in sorted(unknown.items()))
        if n_known == 0:
            raise AnchorError(
                f"{args.ranges}: no range names an anchor of {args.anchors} "
                f"(log ids: {ids}; anchors: {', '.join(sorted(known))})"
            )
        log.warning("%s: ranges from anchor(s) not in %s ignored: %s", args.ranges, args.anchors, ids)
    if n_back > 1:
        log.warning("%s: time ran backwards %d times in all", args.ranges, n_back)
    counts = ", ".join(f"{k} {v}" for k, v in sorted(pos.stats.items())) or "nothing rejected"
    if n_fix == 0:
        # An empty stdout must not look like success without a word: say what the ranges lacked.
        log.warning(
            "%s: no fix (ranges to at least 3 anchors are needed); positioner: %s", args.ranges, counts
        )
    else:
        log.info("%s: %d fixes; positioner: %s", args.ranges, n_fix, counts)
    return 0
