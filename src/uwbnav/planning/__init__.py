"""Planning: maps, clearance, incremental D* Lite and waypoints (pure computation, no drivers).

Public API (docs/planning.md)::

    OccupancyGrid.from_array(arr, resolution=0.1, origin=(0.0, 0.0))
    DStarLite(grid, start=(r, c), goal=(r, c)); .plan(); .update_cells({...}); .move_start(rc); .stats
    load_map(path) -> NavMap;  NavMap, Destination
    RoutePlanner(navmap, params=PlanningParams()); .plan / .move_start / .update_map
    Layout.load(path); Layout.rearranged(rng); Layout.to_navmap(); Layout.save(dir, name)
"""

from uwbnav.planning.dstar_lite import DStarLite
from uwbnav.planning.grid import OccupancyGrid
from uwbnav.planning.layout import Furniture, Layout
from uwbnav.planning.mapfile import load_map, save_map
from uwbnav.planning.navmap import Destination, NavMap
from uwbnav.planning.params import PlanningParams
from uwbnav.planning.route_planner import PlanResult, RoutePlanner, validate_map

__all__ = [
    "DStarLite",
    "Destination",
    "Furniture",
    "Layout",
    "NavMap",
    "OccupancyGrid",
    "PlanResult",
    "PlanningParams",
    "RoutePlanner",
    "load_map",
    "save_map",
    "validate_map",
]
