"""PNG figures of simulated trips: the map, anchors, true walk, estimates, route and instructions.

matplotlib is imported here only (with the non-interactive Agg backend), never by the models.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uwbnav.sim.trial import TrialResult

_COMMAND_COLOURS = {
    "go_straight": "tab:green",
    "turn_left": "tab:blue",
    "turn_right": "tab:orange",
    "rotate_left": "navy",
    "rotate_right": "darkred",
    "arrived": "black",
}


def plot_trial(result: TrialResult, out_path: str | Path) -> Path:
    """Write one trip's figure to ``out_path`` (PNG); returns the path.

    The true room is grey; where the daemon's starting map differs (rearranged furniture), the
    map's obstacles are outlined in red.
    """
    if result.world is None:
        raise ValueError(f"trial {result.seed} carries no world to draw")
    world = result.world
    map_occ = result.map_occ
    anchors = result.anchors
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, x1, y0, y1 = world.extent_m
    fig, ax = plt.subplots(figsize=(7.5, 7.5), dpi=110)
    ax.imshow(
        np.where(world.blocked, 0.55, 1.0),
        cmap="gray",
        vmin=0,
        vmax=1,
        origin="lower",
        extent=(x0, x1, y0, y1),
        interpolation="nearest",
    )
    if (
        map_occ is not None
        and map_occ.blocked.shape == world.blocked.shape
        and (map_occ.blocked != world.blocked).any()
    ):
        ax.contour(
            map_occ.blocked.astype(float),
            levels=[0.5],
            colors="red",
            linewidths=0.8,
            origin="lower",
            extent=(x0, x1, y0, y1),
        )
    for aid, ax_m, ay_m in anchors:
        ax.plot(ax_m, ay_m, "^", color="purple", ms=10)
        ax.annotate(aid, (ax_m, ay_m), textcoords="offset points", xytext=(4, 4), color="purple")
    if result.fixes:
        f = np.array([(x, y) for _, x, y, v in result.fixes if v])
        if len(f):
            ax.plot(f[:, 0], f[:, 1], ".", color="tab:cyan", ms=2, alpha=0.6, label="estimated")
    for i, r in enumerate(result.routes):
        pts = np.array(r.path or r.waypoints)
        if len(pts):
            ax.plot(
                pts[:, 0],
                pts[:, 1],
                "--",
                color="tab:red" if i else "tab:pink",
                lw=1.2,
                alpha=0.9 if i == len(result.routes) - 1 else 0.4,
                label="planned" if i == 0 else ("replanned" if i == 1 else None),
            )
    if result.track:
        tr = np.array([(x, y) for _, x, y, _ in result.track])
        ax.plot(tr[:, 0], tr[:, 1], "-", color="black", lw=1.5, label="true walk")
    for s in result.says:
        c = _COMMAND_COLOURS.get(s.command, "gray")
        ax.plot(*s.true_xy, "o", color=c, ms=5)
        ax.annotate(
            s.command.replace("_", " "),
            s.true_xy,
            fontsize=6,
            color=c,
            textcoords="offset points",
            xytext=(3, -8),
        )
    ax.plot(*result.start_xy, "s", color="tab:green", ms=9, label="start")
    ax.plot(*result.goal_xy, "*", color="gold", mec="black", ms=16, label=f"goal {result.destination}")
    if result.collision_xy:
        ax.plot(*result.collision_xy, "X", color="red", ms=14, label="collision")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"seed {result.seed} · {result.scenario}"
        + (f"/{result.map_update}" if result.map_update != "none" else "")
        + f" · {result.outcome} · {result.time_s:.1f} s · walked {result.walked_m:.1f} m"
        f" / optimal {result.optimal_m:.1f} m",
        fontsize=9,
    )
    ax.legend(loc="upper right", fontsize=7)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
