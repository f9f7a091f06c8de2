"""A route picture for ``uwbnav plan --png``: obstacles, inflation, path, waypoints, places.

Plotting lives here, never in the algorithm modules; matplotlib is imported lazily (Agg backend).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uwbnav.planning.navmap import NavMap
from uwbnav.planning.route_planner import PlanResult


def draw_route(out: Path, nav: NavMap, inflated: np.ndarray, result: PlanResult | None) -> Path:
    """Write a PNG of the map with the route; returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = np.ones((*nav.grid.shape, 3))
    img[inflated] = (0.85, 0.85, 0.95)  # inflation: pale blue
    img[nav.grid] = (0.15, 0.15, 0.15)  # obstacles: dark
    x0, y0 = nav.origin_xy
    extent = (x0, x0 + nav.width_m, y0, y0 + nav.height_m)
    size = max(4.0, min(12.0, max(nav.width_m, nav.height_m) / 3))
    fig, ax = plt.subplots(figsize=(size, size * nav.height_m / nav.width_m + 0.5))
    ax.imshow(img, origin="lower", extent=extent, interpolation="nearest")
    if result is not None and result.path_xy:
        px, py = zip(*result.path_xy, strict=True)
        ax.plot(px, py, color="tab:orange", lw=1, label="cell path")
        wx, wy = zip(*result.waypoints_xy, strict=True)
        ax.plot(wx, wy, "o-", color="tab:red", lw=2, ms=5, label="waypoints")
    for d in nav.destinations:
        ax.plot(d.x_m, d.y_m, "*", color="tab:green", ms=10)
        ax.annotate(d.name, (d.x_m, d.y_m), textcoords="offset points", xytext=(4, 4), fontsize=8)
    for a in nav.anchors:
        ax.plot(a.x_m, a.y_m, "^", color="tab:purple", ms=8)
    title = nav.name or "map"
    if result is not None:
        title += f": {result.length_m:.2f} m" if result.reachable else f": {result.note}"
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if result is not None and result.path_xy:
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
