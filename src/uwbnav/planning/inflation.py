"""Clearance around obstacles: the lethal body-radius inflation, the safety band, the wall cost.

Two tiers, as in Nav2's inflation layer (lethal / inscribed, then a decaying cost):

* *lethal*: a cell is *inflated* (closed to the walker's centre) when its centre is closer than
  the body radius to the edge of an obstacle cell; the map edge counts as an obstacle;
* *safety band*: clearance in ``[body, body + safety_margin)``; open, but a step there costs
  ``1 + wall_cost + safety_cost × depth`` (depth 1 at the lethal edge, 0 at the band's outer
  edge), so a route only squeezes through where there is no reasonable detour, and then along
  the middle of the gap;
* beyond the band ``1 + wall_cost · exp(−decay · (clearance − body − margin))``, zero past
  ``wall_cost_range_m``: the middle of a passage is preferred where there is room.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from uwbnav.planning.params import PlanningParams

#: Multipliers are rounded to this step: few distinct values (shared floats in the planner) and
#: exact comparisons when a map update is diffed.
COST_STEP = 1.0 / 64.0


def clearance_m(blocked: np.ndarray, resolution_m: float) -> np.ndarray:
    """Distance (m) from each cell centre to the nearest obstacle cell edge or the map edge.

    0 inside obstacles. Computed as centre-to-centre Euclidean distance minus half a cell.
    """
    padded = np.ones((blocked.shape[0] + 2, blocked.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = blocked
    edt = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1]
    return np.where(blocked, 0.0, edt * resolution_m - 0.5 * resolution_m)


def _within(blocked: np.ndarray, clear_m: np.ndarray, radius_m: float) -> np.ndarray:
    return np.asarray(blocked, dtype=bool) | (clear_m < radius_m - 1e-9)


def inflate(blocked: np.ndarray, resolution_m: float, body_radius_m: float) -> np.ndarray:
    """Obstacles plus every cell whose centre is closer than ``body_radius_m`` to one."""
    return _within(blocked, clearance_m(blocked, resolution_m), body_radius_m)


def cost_multipliers(clear_m: np.ndarray, params: PlanningParams) -> np.ndarray:
    """Step-cost multipliers (≥ 1) from clearance; 1 beyond the wall-cost range."""
    body, margin = params.body_radius_m, params.safety_margin_m
    beyond = np.maximum(clear_m - body - margin, 0.0)
    extra = params.wall_cost * np.exp(-params.wall_cost_decay_per_m * beyond)
    extra[beyond > params.wall_cost_range_m] = 0.0
    if margin > 0.0:
        depth = np.clip((body + margin - clear_m) / margin, 0.0, 1.0)
        extra = extra + params.safety_cost * depth
    return 1.0 + np.round(extra / COST_STEP) * COST_STEP


def safety_band(clear_m: np.ndarray, params: PlanningParams) -> np.ndarray:
    """Free cells inside the safety band (closer than body radius + safety margin to an obstacle)."""
    return (clear_m >= params.body_radius_m - 1e-9) & (
        clear_m < params.body_radius_m + params.safety_margin_m - 1e-9
    )


@dataclass(frozen=True, eq=False)
class WalkerGrid:
    """What :class:`~uwbnav.planning.RoutePlanner` searches, from a raw obstacle grid.

    ``inflated`` is the zone a route never enters (obstacles and everything closer than
    ``lethal_radius_m``): the status page draws exactly this zone, live and in replay.
    """

    clearance_m: np.ndarray  # metres from each cell centre to the nearest obstacle edge
    inflated: np.ndarray  # bool: closed to the walker's centre (lethal)
    band: np.ndarray  # bool: free cells in the safety band
    cost: np.ndarray  # step-cost multiplier (1 in the lethal zone and beyond the wall-cost range)


def walker_grid(blocked: np.ndarray, resolution_m: float, params: PlanningParams) -> WalkerGrid:
    """The lethal zone, the safety band and the step costs of a raw obstacle grid."""
    clear = clearance_m(blocked, resolution_m)
    inflated = _within(blocked, clear, params.lethal_radius_m)
    cost = cost_multipliers(clear, params)
    cost[inflated] = 1.0
    return WalkerGrid(clear, inflated, safety_band(clear, params) & ~inflated, cost)
