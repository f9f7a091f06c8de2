"""PNG figures of simulated trips: the map, anchors, true walk, estimates, route and instructions.

Instructions are numbered on the map and listed, with their time and words, beside it: several
are often said at one spot (a turn on the spot, its chime and "Stop."), where words would be
written over each other. Instructions said within :data:`CLUSTER_M` of each other in a row
share one label (``3-5``), and every label is placed where it covers no other label, no anchor
name and no instruction's dot (:func:`place_labels`).

matplotlib is imported here only (with the non-interactive Agg backend), never by the models.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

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

#: Instructions said one after another within this distance share one label on the map (metres).
CLUSTER_M = 0.3
#: Where a label may go around its point (offsets in points, nearest first).
_OFFSETS_PT = [
    (r * dx, r * dy)
    for r in (5, 10, 16, 24, 34, 46, 60, 76)
    for dx, dy in ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))
]
#: Lines of the instruction list per column, and columns at most.
_LIST_ROWS = 44
_LIST_COLS = 2


def clusters(points: Sequence[tuple[float, float]], radius_m: float = CLUSTER_M) -> list[list[int]]:
    """Indices of consecutive points within ``radius_m`` of their group's first point, grouped."""
    out: list[list[int]] = []
    for i, (x, y) in enumerate(points):
        if out:
            fx, fy = points[out[-1][0]]
            if (x - fx) ** 2 + (y - fy) ** 2 <= radius_m**2:
                out[-1].append(i)
                continue
        out.append([i])
    return out


def _group_label(indices: list[int]) -> str:
    first, last = indices[0] + 1, indices[-1] + 1
    return str(first) if first == last else f"{first}-{last}"


def _overlap(a: Any, b: Any) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def place_labels(
    ax: Any,
    points: Sequence[tuple[float, float]],
    texts: Sequence[str],
    colours: Sequence[str],
    *,
    avoid: Sequence[Any] = (),
    fontsize: float = 7,
) -> list[Any]:
    """Annotate each point with its text where it overlaps nothing placed before (greedy).

    ``avoid``: display-space boxes (``Bbox``) to keep clear as well. Candidates go round the
    point at growing distances; when none is clear, the one overlapping least is taken. Far
    labels get a thin leader line. Returns the annotations (``gid="say-label"``).
    """
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    inside = ax.get_window_extent(renderer)
    placed = list(avoid)
    pt = fig.dpi / 72.0
    out = []
    for (x, y), text, colour in zip(points, texts, colours, strict=True):
        best = None
        for dx, dy in _OFFSETS_PT:
            ann = _label(ax, text, (x, y), (dx, dy), fontsize, colour)
            ann.update_positions(renderer)
            box = Text.get_window_extent(ann, renderer)  # the words (a leader line may cross others)
            box = Bbox.from_extents(box.x0 - pt, box.y0 - pt, box.x1 + pt, box.y1 + pt)
            cost = sum(_overlap(box, other) for other in placed)
            if not (
                inside.x0 <= box.x0 and box.x1 <= inside.x1 and inside.y0 <= box.y0 and box.y1 <= inside.y1
            ):
                cost += 1e9  # off the map: worse than any overlap
            if best is None or cost < best[0]:
                if best is not None:
                    best[1].remove()
                best = (cost, ann, box, (dx, dy))
            else:
                ann.remove()
            if cost == 0:
                break
        assert best is not None
        _, ann, box, (dx, dy) = best
        if dx * dx + dy * dy > 12 * 12:
            ann.remove()
            leader = {"arrowstyle": "-", "color": colour, "lw": 0.5, "shrinkA": 0, "shrinkB": 2}
            ann = _label(ax, text, (x, y), (dx, dy), fontsize, colour, arrowprops=leader)
        placed.append(box)
        out.append(ann)
    return out


def plot_trial(result: TrialResult, out_path: str | Path) -> Path:
    """Write one trip's figure to ``out_path`` (PNG); returns the path (see :func:`draw_trial`)."""
    import matplotlib.pyplot as plt

    fig = draw_trial(result)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def draw_trial(result: TrialResult) -> Any:
    """One trip's matplotlib figure: the map on the left, the legend and the instructions on the right.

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
    fig = plt.figure(figsize=(10.5, 7.5), dpi=110)
    # Fixed axes (no tight_layout afterwards): labels are placed against the final layout.
    ax = fig.add_axes((0.06, 0.07, 0.62, 0.86))
    side = fig.add_axes((0.70, 0.07, 0.29, 0.86))
    side.set_axis_off()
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
    anchor_labels = []
    for aid, ax_m, ay_m in anchors:
        ax.plot(ax_m, ay_m, "^", color="purple", ms=10)
        anchor_labels.append(
            ax.annotate(
                aid,
                (ax_m, ay_m),
                textcoords="offset points",
                xytext=(4, 4),
                color="purple",
                annotation_clip=False,
            )
        )
    if result.fixes:
        f = np.array([(x, y) for _, x, y, v, _ in result.fixes if v])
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
    colours = [_COMMAND_COLOURS.get(s.command, "gray") for s in result.says]
    for s, c in zip(result.says, colours, strict=True):
        ax.plot(*s.true_xy, "o", color=c, ms=5)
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
    handles, names = ax.get_legend_handles_labels()
    side.legend(handles, names, loc="upper left", fontsize=7, frameon=False)
    fig.canvas.draw()  # the final layout: label boxes measured now stay where they are
    renderer = fig.canvas.get_renderer()
    pt = fig.dpi / 72.0
    avoid = [a.get_window_extent(renderer) for a in anchor_labels]
    marks = [(s.true_xy, 3.0) for s in result.says]  # the dots (5 pt), start, goal and collision
    marks += [(result.start_xy, 5.0), (result.goal_xy, 8.0)]
    if result.collision_xy:
        marks.append((result.collision_xy, 7.0))
    for xy, half_pt in marks:
        px, py = ax.transData.transform(xy)
        avoid.append(_box(px - half_pt * pt, py - half_pt * pt, px + half_pt * pt, py + half_pt * pt))
    groups = clusters([s.true_xy for s in result.says])
    place_labels(
        ax,
        [result.says[g[0]].true_xy for g in groups],
        [_group_label(g) for g in groups],
        [colours[g[0]] for g in groups],
        avoid=avoid,
    )
    _instruction_list(side, result.says, colours)
    return fig


def _box(x0: float, y0: float, x1: float, y1: float) -> Any:
    from matplotlib.transforms import Bbox

    return Bbox.from_extents(x0, y0, x1, y1)


def _instruction_list(side: Any, says: Sequence[Any], colours: Sequence[str]) -> None:
    """Number, time and words of each instruction, in columns under the legend."""
    top = 0.74  # below the legend
    shown = _LIST_ROWS * _LIST_COLS
    step = top / _LIST_ROWS
    for i, (s, c) in enumerate(zip(says[:shown], colours, strict=False)):
        col, row = divmod(i, _LIST_ROWS)
        text = s.command.replace("_", " ")
        side.text(
            col * 0.5,
            top - row * step,
            f"{i + 1:>2}  {s.t:5.1f} s  {text}",
            fontsize=6,
            color=c,
            va="top",
            family="monospace",
            transform=side.transAxes,
            gid="say-list",
        )
    if len(says) > shown:
        side.text(
            0.0,
            top - _LIST_ROWS * step,
            f"... and {len(says) - shown} more",
            fontsize=6,
            va="top",
            transform=side.transAxes,
            gid="say-list",
        )
    side.text(
        0.0,
        top + 0.02,
        "instructions (number on the map, time, command)",
        fontsize=7,
        transform=side.transAxes,
    )


def _label(ax, text, xy, offset_pt, fontsize, colour, **kw):
    """One instruction label ``offset_pt`` points from ``xy``, anchored on the side facing it."""
    dx, dy = offset_pt
    return ax.annotate(
        text,
        xy,
        textcoords="offset points",
        xytext=(dx, dy),
        ha="left" if dx > 0 else "right" if dx < 0 else "center",
        va="bottom" if dy > 0 else "top" if dy < 0 else "center",
        fontsize=fontsize,
        color=colour,
        gid="say-label",
        **kw,
    )
