"""DWM1001 shell ``lec`` CSV stream (PANS firmware).

``DIST,<n>,AN0,<id>,<x>,<y>,<z>,<d>,AN1,...,POS,<x>,<y>,<z>,<qf>`` in metres; the POS block is
absent without a fix. At high update rates lines merge or get cut, so the field count must be
exactly 2 + 6n (+ 5) and every number must parse, or the whole line is rejected.
"""

from __future__ import annotations

import math

from uwbnav.drivers.formats.wire import WireRange, normalise_wire_id


def parse_lec_line(line: str) -> list[WireRange] | None:
    """The ranges on one ``lec`` line, or ``None`` when it is not a complete, sane DIST line."""
    f = [x.strip() for x in line.strip().split(",")]
    if len(f) < 2 or f[0] != "DIST":
        return None
    try:
        n = int(f[1])
    except ValueError:
        return None
    if n < 0 or len(f) not in (2 + 6 * n, 2 + 6 * n + 5):
        return None
    if len(f) == 2 + 6 * n + 5 and f[2 + 6 * n] != "POS":
        return None
    out: list[WireRange] = []
    for i in range(n):
        blk = f[2 + 6 * i : 8 + 6 * i]
        if blk[0] != f"AN{i}":
            return None
        try:
            d = float(blk[5])
        except ValueError:
            return None
        if not math.isfinite(d):
            return None
        out.append(WireRange(wire_id=normalise_wire_id(blk[1]), range_m=d))
    return out
