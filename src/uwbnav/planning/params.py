"""Every planning tunable, declared once with unit, bounds and the reason for its default.

The config loader maps the TOML section ``[planning]`` onto these fields by name, so field names
are config keys. See docs/planning.md for how each one shapes the route.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from uwbnav.errors import ConfigError


def _p(default: float, unit: str, lo: float, hi: float, doc: str) -> Any:
    return field(default=default, metadata={"unit": unit, "min": lo, "max": hi, "doc": doc})


@dataclass(frozen=True, slots=True)
class PlanningParams:
    """Clearance, wall-distance cost, snapping and waypoint tunables of :class:`RoutePlanner`."""

    body_radius_m: float = _p(
        0.25,
        "m",
        0.0,
        1.0,
        "half the shoulder width of an adult (~0.45 m) plus a little: the walker's centre stays this "
        "far from every obstacle, so shoulders do not brush furniture.",
    )
    wall_cost: float = _p(
        1.5,
        "×",
        0.0,
        20.0,
        "extra cost factor of a step right at the edge of the inflation (Nav2 inflation-layer idea): "
        "1.5 makes a step hugging a wall 2.5× as dear, so routes keep to the middle where there is room.",
    )
    wall_cost_decay_per_m: float = _p(
        4.0,
        "1/m",
        0.1,
        50.0,
        "exponential fall-off of the wall cost with clearance beyond the body radius "
        "(Nav2 cost_scaling_factor): the extra cost halves every ~0.17 m.",
    )
    wall_cost_range_m: float = _p(
        0.8,
        "m",
        0.0,
        5.0,
        "clearance beyond the body radius past which no wall cost applies: a 2 m corridor has no "
        "preferred line once its middle is reached, and a long detour is never worth it.",
    )
    max_snap_m: float = _p(
        1.0,
        "m",
        0.0,
        5.0,
        "a start or goal inside an obstacle or its inflation is moved to the nearest free cell at most "
        "this far away (UWB fixes scatter ~0.1–0.3 m, so a fix against a wall is common); further is "
        "reported as unreachable rather than guessed.",
    )
    waypoint_reached_m: float = _p(
        0.35,
        "m",
        0.05,
        2.0,
        "a waypoint counts as passed within this distance: about 3× the UWB RMSE of the paper (11.9 cm).",
    )
    min_waypoint_spacing_m: float = _p(
        0.3,
        "m",
        0.0,
        2.0,
        "waypoints closer together than this are merged: a prompt every step would be noise.",
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            lo, hi = f.metadata["min"], f.metadata["max"]
            if not isinstance(v, int | float) or isinstance(v, bool) or not (lo <= v <= hi):
                raise ConfigError(
                    f"planning.{f.name} must be a number in [{lo}, {hi}] {f.metadata['unit']}, got {v!r}"
                )
