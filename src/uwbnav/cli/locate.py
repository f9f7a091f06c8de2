"""``uwbnav locate``: position fixes from a range log, one JSON line per fix on stdout (CONTRACTS.md)."""

from __future__ import annotations

import argparse
import json
import logging
import sys

from uwbnav.errors import LogFormatError
from uwbnav.logs.reader import LogReport, iter_log
from uwbnav.positioning import METHODS, Positioner, load_anchors, load_calibration
from uwbnav.records import Range

log = logging.getLogger("uwbnav.locate")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("locate", help="position fixes from a range log (JSON Lines on stdout)")
    p.add_argument("--anchors", required=True, metavar="A.json", help="anchors.json (CONTRACTS.md)")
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


def run(args: argparse.Namespace) -> int:
    """Replay the log through a Positioner and print each fix."""
    anchors = load_anchors(args.anchors)
    calib = load_calibration(args.calibration) if args.calibration else None
    pos = Positioner(anchors, method=args.method, tag_height_m=args.tag_height, calibration=calib)
    report = LogReport(args.ranges)
    out = sys.stdout
    n_fix = 0
    for rec in iter_log(args.ranges, report=report, warn=lambda m: log.warning("%s", m)):
        if not isinstance(rec, Range):
            continue
        fix = pos.update(rec)
        if fix is None or (args.valid_only and not fix.valid):
            continue
        out.write(json.dumps(fix.to_dict()) + "\n")
        n_fix += 1
    if report.records == 0:
        raise LogFormatError(f"{args.ranges}: no readable range lines")
    if pos.stats:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(pos.stats.items()))
        log.info("%s: %d fixes; positioner: %s", args.ranges, n_fix, counts)
    return 0
