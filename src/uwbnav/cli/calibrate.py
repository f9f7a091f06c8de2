"""``uwbnav calibrate``: per-anchor range offsets from a recording made at a known point."""

from __future__ import annotations

import argparse
import math
import sys

from uwbnav.errors import CalibrationError
from uwbnav.logs.reader import iter_log
from uwbnav.positioning import calibrate, load_anchors
from uwbnav.records import Range


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("calibrate", help="per-anchor range offsets from a recording at a known point")
    p.add_argument("--anchors", required=True, metavar="A.json", help="anchors.json (CONTRACTS.md)")
    p.add_argument("ranges", metavar="RANGES.jsonl", help="ranges recorded standing (turning slowly) at --at")
    p.add_argument(
        "--at",
        required=True,
        metavar="X,Y[,Z]",
        help="the known tag position, metres (write --at=-1.5,2,1.6 when X is negative)",
    )
    p.add_argument(
        "--tag-height", type=float, default=None, metavar="Z", help="tag z when --at gives X,Y only"
    )
    p.add_argument(
        "-o", "--output", required=True, metavar="CALIB.json", help="where to write the calibration"
    )
    p.set_defaults(func=run)


def parse_point(text: str, tag_height_m: float | None) -> tuple[float, float, float]:
    """``"X,Y"`` or ``"X,Y,Z"`` → (x, y, z); a missing Z comes from ``tag_height_m``."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError as e:
        raise CalibrationError(f"--at {text!r}: expected X,Y or X,Y,Z in metres") from e
    if len(vals) not in (2, 3) or not all(math.isfinite(v) for v in vals):
        raise CalibrationError(f"--at {text!r}: expected X,Y or X,Y,Z in metres")
    if len(vals) == 2:
        if tag_height_m is None:
            raise CalibrationError(
                f"--at {text!r} gives no height: use X,Y,Z or --tag-height (the height difference to each anchor matters)"
            )
        vals.append(tag_height_m)
    return (vals[0], vals[1], vals[2])


def run(args: argparse.Namespace) -> int:
    """Compute and save the offsets; print them."""
    anchors = load_anchors(args.anchors)
    at = parse_point(args.at, args.tag_height)
    ranges = [r for r in iter_log(args.ranges, warn=lambda m: print(f"warning: {m}", file=sys.stderr))]
    ranges = [r for r in ranges if isinstance(r, Range)]
    known = {a.id for a in anchors}
    unknown = sorted({r.anchor for r in ranges} - known)
    if unknown:
        print(
            f"warning: {args.ranges}: ranges from anchor(s) not in {args.anchors} ignored: {', '.join(unknown)}",
            file=sys.stderr,
        )
    cal = calibrate(anchors, ranges, at)
    try:
        cal.save(args.output)
    except OSError as e:
        raise CalibrationError(f"-o {args.output}: cannot write the calibration ({e.strerror or e})") from e
    for aid, off in cal.offsets_m.items():
        print(f"{aid}: {off * 100:+.1f} cm ({cal.meta['samples'][aid]} ranges)")
    print(f"wrote {args.output}")
    return 0
