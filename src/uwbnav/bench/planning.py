"""``uwbnav bench planning``: D* Lite on the paper room and on a generated 100 × 100 m floor.

Scenario on each grid (the walker's grid: obstacles inflated by the 0.25 m body radius, pure
1 / √2 step costs, the planner API of docs/architecture.md): the initial plan (construction included), then
with the walker a quarter of the way along the route, the replan after a 3 × 3 obstacle appears
on the path 1 m ahead, after a furniture block moves onto the path, and after the walker drifts
1 m off the path; cells expanded in each; the same replans by a from-scratch A* for the ratio.
The floor runs in a fresh subprocess so its peak RSS is the planner's, not the whole bench's;
``planner_rss_held_mb`` / ``planner_rss_peak_mb`` are the first planner's own share (RSS it keeps,
and its peak above the RSS before it was built), ``rss_peak_mb`` the whole process's.
"""

from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from uwbnav.planning.astar import AStar
from uwbnav.planning.dstar_lite import DStarLite
from uwbnav.planning.grid import OccupancyGrid
from uwbnav.planning.inflation import inflate
from uwbnav.planning.layout import Layout
from uwbnav.planning.navmap import NavMap
from uwbnav.planning.params import PlanningParams

REPO = Path(__file__).resolve().parents[3]
BODY_RADIUS_M = PlanningParams().body_radius_m  # the walker's body, declared once


def _lab_layout() -> Layout:
    path = REPO / "maps" / "lab" / "layout.yaml"
    if path.is_file():
        return Layout.load(path)
    from uwbnav.planning.floorgen import generate_floor

    return generate_floor(7.5, 7.5, seed=0)


def _ms(f: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = f()
    return (time.perf_counter() - t0) * 1e3, out


def _longest_trip(nav: NavMap, blocked: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    """Doorway (or first destination) to the destination farthest from it."""
    pts = [(d.x_m, d.y_m) for d in nav.destinations]
    start_xy = nav.doorway_xy or pts[0]
    cells = [nav.world_to_cell(x, y) for x, y in pts]
    s = nav.world_to_cell(*start_xy)
    cells = [c for c in cells if not blocked[c] and c != s]
    goal = max(cells, key=lambda c: math.dist(c, s))
    return s, goal


def _scenario(layout: Layout, repeats: int) -> dict[str, Any]:
    nav = layout.to_navmap()
    res = nav.resolution_m
    blocked = inflate(nav.grid, res, BODY_RADIUS_M)
    grid = OccupancyGrid.from_array(blocked, resolution=res)
    start, goal = _longest_trip(nav, blocked)
    one_m = round(1.0 / res)

    # The walker is a quarter of the way along; the changes are fixed once from the first plan,
    # which is also the cold one (first seeding in this process) and the one whose memory counts.
    rss0 = _rss_mb()
    peak_reset = _reset_peak_rss()
    t_first, (p, path0) = _ms(lambda: _fresh(grid, start, goal))
    planner_peak_mb = _status_kb("VmHWM") / 1024 - rss0 if peak_reset else None
    planner_held_mb = _rss_mb() - rss0
    _peak_rss_mb()  # fold this peak into the process peak
    walker = path0[len(path0) // 4]
    i_w = path0.index(walker)
    ahead = path0[min(len(path0) - 2, i_w + one_m)]
    box = {(ahead[0] + dr, ahead[1] + dc): True for dr in (-1, 0, 1) for dc in (-1, 0, 1)}
    box = {c: v for c, v in box.items() if grid.in_bounds(c) and c not in (walker, goal)}
    blocked1 = blocked.copy()
    for c in box:
        blocked1[c] = True
    moved = _shift_nearest_furniture(layout, nav, path0[i_w:], goal)
    blocked2 = inflate(moved.render(), res, BODY_RADIUS_M)
    blocked2[walker] = blocked[walker]
    blocked2[goal] = blocked[goal]
    furniture = {(int(r), int(c)): bool(blocked2[r, c]) for r, c in np.argwhere(blocked2 != blocked).tolist()}
    drift = _drift_cell(blocked, path0, walker, one_m)
    phases: dict[str, Callable[[DStarLite], Any]] = {
        "obstacle": lambda p: (p.update_cells(box), p.plan()),
        "furniture": lambda p: (p.update_cells(furniture), p.plan()),
        "drift": lambda p: (p.move_start(drift), p.plan()),
    }
    times: dict[str, list[float]] = {k: [] for k in ("initial", "move", *phases, "chain")}
    expanded: dict[str, int] = {}
    for _ in range(repeats):
        del p  # one planner alive at a time, so the RSS peak is one planner's
        t, (p, _) = _ms(lambda: _fresh(grid, start, goal))
        times["initial"].append(t)
        expanded["initial"] = int(p.stats["last_expanded"])
        t, _ = _ms(lambda p=p: (p.move_start(walker), p.plan()))
        times["move"].append(t)
        expanded["move"] = int(p.stats["last_expanded"])
        # Each change on its own, from the state right after the walker's move ...
        for name, phase in phases.items():
            del p
            p, _ = _fresh(grid, start, goal)
            p.move_start(walker)
            p.plan()
            t, _ = _ms(lambda p=p, f=phase: f(p))
            times[name].append(t)
            expanded[name] = int(p.stats["last_expanded"])
        # ... and all three one after the other on one planner, as a walk would meet them.
        del p
        p, _ = _fresh(grid, start, goal)
        p.move_start(walker)
        p.plan()
        chain = {**furniture, **box}
        base = int(p.stats["expanded"])
        t, _ = _ms(lambda p=p, ch=chain: [(p.update_cells(ch), p.plan()), (p.move_start(drift), p.plan())])
        times["chain"].append(t)
        expanded["chain"] = int(p.stats["expanded"]) - base
    expanded["furniture_cells_changed"] = len(furniture)
    hwm_mb = _peak_rss_mb()
    # From-scratch A* on the same three changed grids.
    astar_ms: dict[str, float] = {}
    a_exp: dict[str, int] = {}
    blocked3 = blocked.copy()
    for c, v in furniture.items():
        blocked3[c] = v
    for name, grid_b, s in (
        ("obstacle", blocked1, walker),
        ("furniture", blocked3, walker),
        ("drift", blocked, drift),
    ):
        a = AStar(grid_b)
        ts = []
        for _ in range(max(1, repeats // 3)):
            t, _ = _ms(lambda a=a, s=s: a.plan(s, goal))
            ts.append(t)
        astar_ms[name] = statistics.median(ts)
        a_exp[name] = a.expanded
    med = {k: statistics.median(v) for k, v in times.items()}
    out: dict[str, Any] = {
        "grid": f"{grid.shape[0]}x{grid.shape[1]}",
        "free_cells": int((~blocked).sum()),
        "path_cells": len(path0),
        "seeded": bool(p.stats["seeded"]),
    }
    out["initial_first_ms"] = round(t_first, 3)
    for k in ("initial", "move", "obstacle", "furniture", "drift", "chain"):
        out[f"{k}_ms"] = round(med[k], 3)
        out[f"{k}_expanded"] = expanded[k]
    out["planner_rss_held_mb"] = round(planner_held_mb, 1)
    out["planner_rss_peak_mb"] = None if planner_peak_mb is None else round(planner_peak_mb, 1)
    out["furniture_cells_changed"] = expanded["furniture_cells_changed"]
    out["rss_peak_before_astar_mb"] = round(hwm_mb, 1)
    for k in ("obstacle", "furniture", "drift"):
        out[f"astar_{k}_ms"] = round(astar_ms[k], 3)
        out[f"astar_{k}_expanded"] = a_exp[k]
        out[f"speedup_{k}"] = round(astar_ms[k] / max(med[k], 1e-6), 1)
    return out


def _fresh(grid: OccupancyGrid, start: tuple[int, int], goal: tuple[int, int]) -> tuple[DStarLite, list]:
    p = DStarLite(grid, start, goal)
    return p, p.plan()


def _shift_nearest_furniture(layout: Layout, nav: NavMap, ahead: list, goal: tuple[int, int]) -> Layout:
    """Shift the movable piece nearest to the path ahead by 1 m towards the path (if it stays reachable)."""
    from dataclasses import replace

    pts = np.array([nav.cell_to_world(r, c) for r, c in ahead])
    candidates = []
    for f in layout.furniture:
        if not f.movable:
            continue
        cx, cy = (f.x0_m + f.x1_m) / 2, (f.y0_m + f.y1_m) / 2
        d = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)
        i = int(np.argmin(d))
        candidates.append((float(d[i]), f, pts[i] - (cx, cy)))
    for _, f, v in sorted(candidates, key=lambda t: t[0]):
        # Move along the dominant axis, so the piece stays on the grid.
        dx, dy = (
            (math.copysign(1.0, v[0]), 0.0) if abs(v[0]) >= abs(v[1]) else (0.0, math.copysign(1.0, v[1]))
        )
        new = replace(f, x0_m=f.x0_m + dx, y0_m=f.y0_m + dy, x1_m=f.x1_m + dx, y1_m=f.y1_m + dy)
        cand = replace(layout, furniture=tuple(new if g is f else g for g in layout.furniture))
        grid = inflate(cand.render(), nav.resolution_m, BODY_RADIUS_M)
        labels, _ = ndimage.label(~grid)  # 4-connected = 8-connected without corner cutting
        if not grid[goal] and labels[ahead[0]] == labels[goal] != 0:
            return cand
    return layout


def _drift_cell(blocked: np.ndarray, path: list, walker: tuple[int, int], dist: int) -> tuple[int, int]:
    i = path.index(walker) if walker in path else 0
    a, b = path[max(0, i - 1)], path[min(len(path) - 1, i + 1)]
    dr, dc = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dr, dc) or 1.0
    for side in (1, -1):
        for k in range(dist, 0, -1):
            r = round(walker[0] + side * dc / n * k)
            c = round(walker[1] - side * dr / n * k)
            if 0 <= r < blocked.shape[0] and 0 <= c < blocked.shape[1] and not blocked[r, c]:
                return (r, c)
    return walker


def _route_planner_figures(repeats: int) -> dict[str, Any]:
    import random

    from uwbnav.planning.route_planner import RoutePlanner

    layout = _lab_layout()
    nav = layout.to_navmap()
    door = nav.doorway_xy or (nav.destinations[0].x_m, nav.destinations[0].y_m)
    far = max(nav.destinations, key=lambda d: math.dist((d.x_m, d.y_m), door))
    rearranged = layout.rearranged(random.Random(7)).to_navmap()
    plan_t, move_t, upd_t = [], [], []
    for _ in range(repeats):
        rp = RoutePlanner(nav)
        t, r = _ms(lambda rp=rp: rp.plan(door, (far.x_m, far.y_m)))
        plan_t.append(t)
        mid = r.path_xy[len(r.path_xy) // 4]
        t, _ = _ms(lambda rp=rp, m=mid: rp.move_start(m))
        move_t.append(t)
        t, (n, r2) = _ms(lambda rp=rp: rp.update_map(rearranged))
        upd_t.append(t)
    return {
        "plan_ms": round(statistics.median(plan_t), 3),
        "plan_expanded": r.expanded,
        "waypoints": len(r.waypoints_xy),
        "path_cells": len(r.path_xy),
        "move_start_ms": round(statistics.median(move_t), 3),
        "rearranged_update_map_ms": round(statistics.median(upd_t), 3),
        "rearranged_cells_changed": n,
        "rearranged_expanded": r2.expanded if r2 else 0,
    }


def floor_figures(size_m: float, repeats: int) -> dict[str, Any]:
    """The floor scenario with RSS figures (run in a fresh process by :func:`run`)."""
    from uwbnav.planning.floorgen import generate_floor

    base = _rss_mb()
    layout = generate_floor(size_m, size_m, seed=0)
    out = _scenario(layout, repeats)
    out["rss_baseline_mb"] = round(base, 1)
    out["rss_peak_mb"] = round(_peak_rss_mb(), 1)
    return out


def _rss_mb() -> float:
    return _status_kb("VmRSS") / 1024


_peak_seen_mb = 0.0  # the process peak from before the last reset of the kernel's high-water mark


def _peak_rss_mb() -> float:
    """Peak RSS of the whole process so far (across resets by :func:`_reset_peak_rss`)."""
    global _peak_seen_mb
    _peak_seen_mb = max(_peak_seen_mb, _status_kb("VmHWM") / 1024)
    return _peak_seen_mb


def _reset_peak_rss() -> bool:
    """Restart the kernel's RSS high-water mark at the current RSS (Linux); False if impossible.

    So the peak of one planner's construction and seeding can be measured on its own.
    """
    global _peak_seen_mb
    before = _peak_rss_mb()
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    _peak_seen_mb = before  # VmHWM restarts here; read it raw for the peak since the reset
    return True


def _status_kb(key: str) -> float:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return float(line.split()[1])
    except OSError:
        pass
    import resource

    return float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def run(quick: bool = False) -> dict[str, Any]:
    """All planning figures (times in ms, medians over repeats)."""
    repeats = 5 if quick else 30
    figures: dict[str, Any] = {"room": _scenario(_lab_layout(), repeats)}
    figures["room"].pop("rss_peak_before_astar_mb")  # this process holds more than the room planner
    figures["room_route_planner"] = _route_planner_figures(3 if quick else 15)
    size_m = 40.0 if quick else 100.0
    code = (
        "import json, sys; from uwbnav.bench.planning import floor_figures; "
        f"print(json.dumps(floor_figures({size_m}, {1 if quick else 3})))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"floor benchmark failed: {proc.stderr.strip().splitlines()[-1:]}")
    figures["floor"] = json.loads(proc.stdout.strip().splitlines()[-1])
    return figures
