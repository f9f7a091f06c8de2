"""World-coordinate route planning for a walker: inflation, wall cost, D* Lite, waypoints.

:class:`RoutePlanner` owns one :class:`DStarLite` per goal. Moving the start, or a map change
(diffed cell by cell on the inflated cost grid), is handed to the same D* Lite instance, so the
repair is local. Starts and goals inside an obstacle or its inflation are moved to the nearest
free cell (at most ``PlanningParams.max_snap_m`` away) and the result's ``note`` says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from uwbnav.errors import PlanError
from uwbnav.planning.dstar_lite import DStarLite
from uwbnav.planning.grid import Cell, OccupancyGrid
from uwbnav.planning.inflation import walker_grid
from uwbnav.planning.navmap import NavMap
from uwbnav.planning.params import PlanningParams
from uwbnav.planning.waypoints import polyline_length, simplify

XY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PlanResult:
    """A planned route in map metres. ``length_m`` is the waypoint polyline's length (0 if unreachable)."""

    path_xy: list[XY]
    waypoints_xy: list[XY]
    length_m: float
    expanded: int
    reachable: bool
    note: str = ""
    start_xy: XY | None = field(default=None, compare=False)
    goal_xy: XY | None = field(default=None, compare=False)

    def to_dict(self) -> dict[str, object]:
        """The ``uwbnav plan --json`` object (docs/formats.md), ``reachable`` and ``note`` included."""
        return {
            "path": [[round(x, 3), round(y, 3)] for x, y in self.path_xy],
            "waypoints": [[round(x, 3), round(y, 3)] for x, y in self.waypoints_xy],
            "length_m": round(self.length_m, 3),
            "expanded": self.expanded,
            "reachable": self.reachable,
            "note": self.note,
        }


class RoutePlanner:
    """Plans walker routes on a :class:`NavMap` with clearance and a wall-distance cost."""

    def __init__(self, navmap: NavMap, *, params: PlanningParams | None = None) -> None:
        self.params = params or PlanningParams()
        self._set_map(navmap)
        self.planner: DStarLite | None = None
        self._goal_cell: Cell | None = None
        self._goal_xy: XY | None = None
        self._goal_note = ""
        self._start_xy: XY | None = None
        self.route: PlanResult | None = None

    def _set_map(self, navmap: NavMap) -> None:
        self.navmap = navmap
        p = self.params
        grid = walker_grid(np.asarray(navmap.grid, dtype=bool), navmap.resolution_m, p)
        #: Metres from each cell centre to the nearest obstacle edge (0 inside obstacles).
        self.clearance: np.ndarray = grid.clearance_m
        #: True where the walker's centre may not be: obstacles and their inflation (lethal): the
        #: body radius plus the passage margin, so no route squeezes through a gap guidance
        #: cannot steer a person through. The status page draws this zone.
        self.inflated: np.ndarray = grid.inflated
        #: Free cells in the safety band: open, but only where the room leaves no other way.
        self.band: np.ndarray = grid.band
        #: Step-cost multiplier per cell (1 = no wall cost).
        self.cost: np.ndarray = grid.cost

    def clearance_at(self, x_m: float, y_m: float) -> float:
        """Metres from the point's cell centre to the nearest obstacle edge of the current map.

        0 inside an obstacle or off the map (the map edge is a wall). For guidance: how much
        room the walker has where the fix puts them.
        """
        nav = self.navmap
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            return 0.0
        cell = nav.world_to_cell(x_m, y_m)
        if not nav.in_bounds(cell):
            return 0.0
        return float(self.clearance[cell])

    # -- planning -----------------------------------------------------------------------------

    def plan(self, start_xy: XY, goal_xy: XY) -> PlanResult:
        """Route from ``start_xy`` to ``goal_xy`` (map metres); reuses the search if the goal is unchanged."""
        goal = self._snap(goal_xy, "goal")
        if isinstance(goal, str):
            return self._unreachable(goal, start_xy, goal_xy)
        goal_cell, goal_note = goal
        self._goal_xy = goal_xy
        self._goal_note = goal_note
        if self.planner is None or goal_cell != self._goal_cell:
            self.planner = None
            self._goal_cell = goal_cell
        return self.move_start(start_xy)

    def move_start(self, xy: XY) -> PlanResult:
        """The walker is at ``xy``: incremental replan to the current goal."""
        if self._goal_cell is None or self._goal_xy is None:
            raise PlanError("move_start before plan(): no goal has been set")
        self._start_xy = xy
        start = self._snap(xy, "start")
        if isinstance(start, str):
            return self._unreachable(start, xy, self._goal_xy)
        start_cell, start_note = start
        if self.planner is None:
            grid = OccupancyGrid(self.inflated, self.navmap.resolution_m, self.navmap.origin_xy)
            self.planner = DStarLite(grid, start_cell, self._goal_cell, cost=self.cost)
        else:
            self.planner.move_start(start_cell)
        cells = self.planner.plan()
        # Cells the seed Dijkstra settled count too: "expanded" is the work this plan took.
        expanded = int(self.planner.stats["last_expanded"]) + int(self.planner.stats["last_seeded"])
        notes = [n for n in (start_note, self._goal_note) if n]
        if not cells:
            notes.append("no route: the goal cannot be reached from here (walled off or the way is blocked)")
            return self._unreachable("; ".join(notes), xy, self._goal_xy, expanded)
        return self._result(
            cells, xy, self._goal_xy, start_note == "", self._goal_note == "", expanded, notes
        )

    def update_map(self, navmap: NavMap) -> tuple[int, PlanResult | None]:
        """Switch to a changed map; returns ``(cells changed, new route or None)``.

        Only the cells whose inflated state or cost changed go to D* Lite. A route is replanned
        when one exists (from the last start); a different grid size or frame starts afresh.
        """
        old = self.navmap
        same_frame = (
            navmap.grid.shape == old.grid.shape
            and navmap.resolution_m == old.resolution_m
            and navmap.origin_xy == old.origin_xy
        )
        old_inflated, old_cost = self.inflated, self.cost
        self._set_map(navmap)
        if not same_frame:
            self.planner = None
            self._goal_cell = None
            n = int(navmap.grid.size)
        else:
            diff = (old_inflated != self.inflated) | (old_cost != self.cost)
            idx = np.argwhere(diff)
            n = len(idx)
            if n and self.planner is not None:
                inf = self.inflated
                cost = self.cost
                self.planner.update_costs(
                    {(int(r), int(c)): (bool(inf[r, c]), float(cost[r, c])) for r, c in idx.tolist()}
                )
        if self._goal_xy is None or self._start_xy is None:
            return n, None
        if self._goal_cell is not None and self.inflated[self._goal_cell]:
            self.planner = None  # the goal itself is now covered: snap it again
        if self.planner is None:
            return n, self.plan(self._start_xy, self._goal_xy)
        return n, self.move_start(self._start_xy)

    # -- helpers ----------------------------------------------------------------------------------

    def _snap(self, xy: XY, what: str) -> tuple[Cell, str] | str:
        """The free cell for ``xy`` and a note if it had to be moved; or a reason string."""
        nav = self.navmap
        x, y = xy
        if not (math.isfinite(x) and math.isfinite(y)):
            return f"no route: the {what} ({x}, {y}) is not a finite position"
        cell = nav.world_to_cell(x, y)
        if not nav.in_bounds(cell):
            return (
                f"no route: the {what} ({x:.2f}, {y:.2f}) is outside the map "
                f"({nav.origin_xy[0]:.1f}..{nav.origin_xy[0] + nav.width_m:.1f} x "
                f"{nav.origin_xy[1]:.1f}..{nav.origin_xy[1] + nav.height_m:.1f} m)"
            )
        if not self.inflated[cell]:
            return cell, ""
        inside = "an obstacle" if nav.grid[cell] else "the inflation"
        res = nav.resolution_m
        k = math.ceil(self.params.max_snap_m / res)
        r0, c0 = max(0, cell[0] - k), max(0, cell[1] - k)
        window = ~self.inflated[r0 : cell[0] + k + 1, c0 : cell[1] + k + 1]
        rr, cc = np.nonzero(window)
        if len(rr):
            # Distance from the point itself to each free cell centre.
            cx = nav.origin_xy[0] + (cc + c0 + 0.5) * res
            cy = nav.origin_xy[1] + (rr + r0 + 0.5) * res
            d2 = (cx - x) ** 2 + (cy - y) ** 2
            i = int(np.argmin(d2))
            d = math.sqrt(float(d2[i]))
            if d <= self.params.max_snap_m + 1e-9:
                moved = max(d, res / 2)
                return (
                    (int(rr[i] + r0), int(cc[i] + c0)),
                    f"{what} was inside {inside}; moved {moved:.1f} m to the nearest free cell",
                )
        return (
            f"no route: the {what} is inside {inside} and no free cell is within "
            f"{self.params.max_snap_m:.1f} m"
        )

    def _result(
        self,
        cells: list[Cell],
        start_xy: XY,
        goal_xy: XY,
        start_exact: bool,
        goal_exact: bool,
        expanded: int,
        notes: list[str],
    ) -> PlanResult:
        nav = self.navmap
        path_xy = [nav.cell_to_world(r, c) for r, c in cells]
        # The walker's own position and the destination point replace their cell centres when
        # they were free: the first prompt then points from where the walker really is.
        if start_exact:
            path_xy[0] = (float(start_xy[0]), float(start_xy[1]))
        if goal_exact:
            path_xy[-1] = (float(goal_xy[0]), float(goal_xy[1]))
        if len(cells) == 1:
            end = (float(goal_xy[0]), float(goal_xy[1])) if goal_exact else path_xy[0]
            path_xy = [path_xy[0], end]
            waypoints = list(path_xy)
        else:
            spacing = self.params.min_waypoint_spacing_m / nav.resolution_m
            idx = simplify(cells, self.inflated, self.cost, min_spacing_cells=spacing, band=self.band)
            waypoints = [path_xy[i] for i in idx]
        result = PlanResult(
            path_xy=path_xy,
            waypoints_xy=waypoints,
            length_m=polyline_length(waypoints),
            expanded=expanded,
            reachable=True,
            note="; ".join(notes),
            start_xy=path_xy[0],
            goal_xy=path_xy[-1],
        )
        self.route = result
        return result

    def _unreachable(self, note: str, start_xy: XY, goal_xy: XY, expanded: int = 0) -> PlanResult:
        result = PlanResult([], [], 0.0, expanded, False, note, start_xy, goal_xy)
        self.route = result
        return result


def validate_map(navmap: NavMap, params: PlanningParams | None = None) -> list[str]:
    """Problems a map would cause a walker: destinations in obstacles/inflation or cut off."""
    from scipy import ndimage

    rp = RoutePlanner(navmap, params=params)
    labels, _ = ndimage.label(~rp.inflated)
    problems = []
    seen: dict[int, str] = {}
    for d in navmap.destinations:
        cell = navmap.world_to_cell(d.x_m, d.y_m)
        if not navmap.in_bounds(cell):
            problems.append(f"destination {d.name!r} is outside the map")
            continue
        if rp.inflated[cell]:
            problems.append(f"destination {d.name!r} is inside an obstacle or its inflation")
            continue
        seen.setdefault(int(labels[cell]), d.name)
    if len(seen) > 1:
        problems.append("destinations are in separate areas: " + ", ".join(sorted(seen.values())))
    return problems
