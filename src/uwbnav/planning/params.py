"""Every planning tunable, declared once with unit, bounds and the reason for its default.

The config loader maps the TOML section ``[planning]`` onto these fields by name, so field names
are config keys. See docs/planning.md for how each one shapes the route.
"""

from __future__ import annotations

from dataclasses import dataclass

from uwbnav.tunables import check_bounds, tunable


@dataclass(frozen=True, slots=True)
class PlanningParams:
    """Clearance (lethal body radius, safety band), wall cost, snapping and waypoint tunables."""

    body_radius_m: float = tunable(
        0.25,
        "m",
        0.0,
        1.0,
        "half the shoulder width of an adult (~0.45 m) plus a little: the walker's centre stays this "
        "far from every obstacle, so shoulders do not brush furniture.",
    )
    passage_margin_m: float = tunable(
        0.15,
        "m",
        0.0,
        1.0,
        "routes keep the walker's centre at least body_radius_m + this from obstacles (no gap "
        "narrower than 2 × 0.4 = 0.8 m, a doorway, is used): a voice-guided walker holds a line to "
        "~±0.1 m at best and the fix adds as much, so a gap with 5–10 cm to spare is a collision "
        "or a stand-and-turn loop in waiting (ADA asks 0.81 m at doors, 0.91 m along routes). "
        "Simulated rearranged room: 0 → 0.1 m took success from 94.5 % to 95.5 %; 0.1 → 0.15 m "
        "from 96 % to 97.5–98 % (0.2 m is the same on the 0.1 m grid).",
    )
    safety_margin_m: float = tunable(
        0.3,
        "m",
        0.0,
        1.0,
        "width of the safety band beyond the body radius (Nav2's lethal / inscribed split): a walker "
        "guided by voice tracks a line only to ~±0.2 m (0.5–1.5 s reactions, 10–30° corrections) and "
        "the UWB fix adds ~0.1 m, so routes keep this much room wherever the room allows it.",
    )
    safety_cost: float = tunable(
        30.0,
        "×",
        0.0,
        100.0,
        "extra cost factor of a step at the lethal edge of the safety band, falling linearly to "
        "wall_cost at its outer edge: a route passes through the band only where the room leaves "
        "no detour shorter than ~safety_cost × the squeezed length, and then along its middle.",
    )
    wall_cost: float = tunable(
        1.5,
        "×",
        0.0,
        20.0,
        "extra cost factor of a step at the outer edge of the safety band (Nav2 inflation-layer "
        "idea), decaying with clearance: routes keep to the middle of a passage where there is room.",
    )
    wall_cost_decay_per_m: float = tunable(
        4.0,
        "1/m",
        0.1,
        50.0,
        "exponential fall-off of the wall cost with clearance beyond the safety band "
        "(Nav2 cost_scaling_factor): the extra cost halves every ~0.17 m.",
    )
    wall_cost_range_m: float = tunable(
        0.8,
        "m",
        0.0,
        5.0,
        "clearance beyond the safety band past which no wall cost applies: a 2 m corridor has no "
        "preferred line once its middle is reached, and a long detour is never worth it.",
    )
    max_snap_m: float = tunable(
        1.0,
        "m",
        0.0,
        5.0,
        "a start or goal inside an obstacle or its inflation is moved to the nearest free cell at most "
        "this far away (UWB fixes scatter ~0.1–0.3 m, so a fix against a wall is common); further is "
        "reported as unreachable rather than guessed.",
    )
    min_waypoint_spacing_m: float = tunable(
        0.3,
        "m",
        0.0,
        2.0,
        "waypoints closer together than this are merged: a prompt every step would be noise.",
    )

    @property
    def lethal_radius_m(self) -> float:
        """Closest the walker's centre may come to an obstacle on a route: body + passage margin."""
        return self.body_radius_m + self.passage_margin_m

    def __post_init__(self) -> None:
        check_bounds(self, "planning")
