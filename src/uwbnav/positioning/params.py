"""Every positioning threshold, declared once with unit, bounds and the reason for its default.

The config loader maps the TOML section ``[positioning]`` onto these fields by name, so the field
names are config keys. Defaults were tuned on the real recordings in ``tests/data/`` (see
docs/positioning.md for the figures).
"""

from __future__ import annotations

from dataclasses import dataclass

from uwbnav.tunables import check_bounds, tunable


@dataclass(frozen=True, slots=True)
class PositioningParams:
    """Tunables of the solvers, the filter and the fix quality flag."""

    range_sigma_m: float = tunable(
        0.08,
        "m",
        0.005,
        1.0,
        "1σ LOS range noise: the LIAS recordings show a range-residual MAD of 6.6 cm.",
    )
    accel_sigma_mps2: float = tunable(
        1.0,
        "m/s²",
        0.05,
        10.0,
        "walking-model acceleration noise: a pedestrian starts, stops and turns at ~1 m/s².",
    )
    offset_prior_sigma_m: float = tunable(
        0.3,
        "m",
        0.0,
        2.0,
        "1σ of the unknown common range offset before calibration (DW1000 ranges read 10–27 cm long).",
    )
    calibrated_offset_sigma_m: float = tunable(
        0.03,
        "m",
        0.0,
        1.0,
        "1σ of what is left of the common offset after a calibration: a few cm of drift.",
    )
    offset_walk_m: float = tunable(
        0.003,
        "m/√s",
        0.0,
        0.1,
        "random walk of the common offset (antenna delay drifts slowly with temperature).",
    )
    gate_sigma: float = tunable(
        3.0,
        "σ",
        1.0,
        10.0,
        "innovation gate: a range further than this from the prediction is not applied (HARDWARE.md §1.4).",
    )
    gate_floor_m: float = tunable(
        0.25,
        "m",
        0.0,
        2.0,
        "never gate a range closer than this to its prediction, so a confident filter is not starved.",
    )
    nlos_gate_m: float = tunable(
        0.5,
        "m",
        0.05,
        3.0,
        "robust fix: a range this much longer than the other anchors predict is rejected as NLOS; a body "
        "in the path adds 0.3–1 m, while per-anchor bias left after calibration is 10–15 cm.",
    )
    min_range_m: float = tunable(
        -0.3,
        "m",
        -5.0,
        0.0,
        "ranges below this are rejected: DW1000 ranges go slightly negative at very short range only.",
    )
    max_range_m: float = tunable(
        60.0,
        "m",
        1.0,
        300.0,
        "ranges above this are rejected as corrupt (indoor DWM1000 links do not reach further).",
    )
    epoch_window_s: float = tunable(
        0.3,
        "s",
        0.01,
        5.0,
        "ls/robust: ranges this close in time form one epoch (one range per anchor).",
    )
    max_gap_s: float = tunable(
        1.0,
        "s",
        0.1,
        60.0,
        "filter: after this long without an applied range the track restarts from a robust fix: a walker "
        "covers ~1.3 m in 1 s, and one range applied to so wide a prior can drag it the wrong way.",
    )
    gated_fraction_max: float = tunable(
        0.25,
        "",
        0.0,
        1.0,
        "filter: when more than this share of the last 3 rounds of ranges was gated, the fix is not valid "
        "(the track and the ranges disagree; a lone NLOS spike is fine, a pattern is not).",
    )
    anchor_stale_s: float = tunable(
        1.5,
        "s",
        0.1,
        30.0,
        "an anchor whose last applied range is older than this no longer counts towards a valid fix.",
    )
    max_error_m: float = tunable(
        0.6,
        "m",
        0.05,
        10.0,
        "a fix with a larger 1σ horizontal error estimate is marked invalid: wrong side of a doorway.",
    )
    max_residual_m: float = tunable(
        0.3,
        "m",
        0.01,
        5.0,
        "ls/robust: a fix whose RMS range residual exceeds this is marked invalid (inconsistent ranges).",
    )
    max_speed_mps: float = tunable(
        2.5,
        "m/s",
        0.5,
        10.0,
        "faster apparent motion than a walking person is a jump, not a walk.",
    )

    def __post_init__(self) -> None:
        check_bounds(self, "positioning")
