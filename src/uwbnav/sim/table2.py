"""The paper's Table II reproduced in simulation: eq. 7 at five test points, 50 readings each.

A *reading* is one round of ranges to every anchor (the tag ranges one anchor at a time, as on
the helmet; a dropped exchange is retried until the round is complete), solved with the paper's
eq. 7 in 2-D at the known tag height. The error of a reading is the horizontal distance to the
true point. The tag stands still on a tripod: no body shadowing. The furniture of the room is
there, so a test point with a cabinet between it and an anchor sees NLOS ranges, as in the paper.

The radio defaults (:class:`uwbnav.sim.radio.RadioParams`) were chosen so that this table comes
out like the paper's (mean 10.9 cm, max 18.6 cm, RMSE 11.9 cm on average); docs/simulation.md
says how.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.positioning.eq7 import solve_eq7
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.radio import Radio, RadioParams

#: Table II of the paper: name, true (x, y) in m, mean / max / RMSE error in cm.
PAPER_TABLE2: tuple[tuple[str, tuple[float, float], float, float, float], ...] = (
    ("P1", (0.5, 0.5), 8.2, 14.5, 9.1),
    ("P2", (2.5, 1.5), 11.4, 19.3, 12.7),
    ("P3", (3.75, 3.75), 9.8, 16.2, 10.3),
    ("P4", (1.5, 5.0), 12.6, 21.4, 13.9),
    ("P5", (5.0, 2.0), 10.1, 17.8, 11.2),
)
PAPER_AVERAGE_CM = (10.9, 18.6, 11.9)
READINGS_PER_POINT = 50


@dataclass(frozen=True, slots=True)
class Table2Row:
    """One test point's figures (centimetres)."""

    name: str
    x_m: float
    y_m: float
    mean_cm: float
    max_cm: float
    rmse_cm: float
    paper_mean_cm: float
    paper_max_cm: float
    paper_rmse_cm: float


def _reading(
    radio: Radio, anchors: Sequence[Anchor], xyz: tuple[float, float, float], t: float
) -> dict[str, float]:
    ranges: dict[str, float] = {}
    for a in radio.anchors:
        for _ in range(20):  # retry dropped exchanges; 20 misses in a row does not happen at p < 0.5
            t += 1.0 / radio.params.rate_hz
            r = radio.sample(t, xyz, a, None)
            if r is not None:
                ranges[a.id] = r.range_m
                break
    return ranges


def reproduce_table2(
    anchors: Sequence[Anchor],
    occupancy: Occupancy,
    *,
    params: RadioParams | None = None,
    seed: int = 0,
    tag_height_m: float = 1.7,
    readings: int = READINGS_PER_POINT,
) -> list[Table2Row]:
    """Eq. 7 errors at P1..P5 (``readings`` each) with the simulated radio; one row per point."""
    p = params or RadioParams()
    # A tripod in a still room: no total outages during the 50 readings.
    p = replace(p, outage_rate_hz=0.0)
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    radio = Radio(anchors, occupancy, p, rng)
    solver_anchors = list(anchors)
    rows: list[Table2Row] = []
    t = 0.0
    for name, (x, y), pm, px, pr in PAPER_TABLE2:
        errs = []
        for _ in range(readings):
            ranges = _reading(radio, solver_anchors, (x, y, tag_height_m), t)
            t += 1.0
            if len(ranges) < 3:
                continue
            sol = solve_eq7(solver_anchors, ranges, tag_height_m=tag_height_m)
            errs.append(math.hypot(sol.x_m - x, sol.y_m - y))
        e = np.array(errs) * 100.0
        rows.append(
            Table2Row(name, x, y, float(e.mean()), float(e.max()), float(np.sqrt(np.mean(e**2))), pm, px, pr)
        )
    return rows


def average(rows: Sequence[Table2Row]) -> tuple[float, float, float]:
    """(mean, max, RMSE) averaged over the points, in cm, as the paper's last row."""
    return (
        float(np.mean([r.mean_cm for r in rows])),
        float(np.mean([r.max_cm for r in rows])),
        float(np.mean([r.rmse_cm for r in rows])),
    )


def format_table2(rows: Sequence[Table2Row]) -> str:
    """The table as text: simulated figures beside the paper's."""
    lines = [
        "Table II (eq. 7, 50 readings per point): simulated / paper, cm",
        f"{'point':<6} {'position (m)':<14} {'mean':>13} {'max':>13} {'RMSE':>13}",
    ]
    for r in rows:
        lines.append(
            f"{r.name:<6} ({r.x_m:g}, {r.y_m:g}){'':<{max(0, 14 - len(f'({r.x_m:g}, {r.y_m:g})'))}}"
            f" {r.mean_cm:5.1f} / {r.paper_mean_cm:5.1f} {r.max_cm:5.1f} / {r.paper_max_cm:5.1f}"
            f" {r.rmse_cm:5.1f} / {r.paper_rmse_cm:5.1f}"
        )
    m, x, s = average(rows)
    pm, px, ps = PAPER_AVERAGE_CM
    lines.append(f"{'avg':<6} {'':<14} {m:5.1f} / {pm:5.1f} {x:5.1f} / {px:5.1f} {s:5.1f} / {ps:5.1f}")
    return "\n".join(lines)
