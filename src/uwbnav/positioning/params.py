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
    anchor_offset_sigma_m: float = tunable(
        0.03,
        "m",
        0.0,
        0.5,
        "filter: prior 1σ of each anchor's own range offset (antenna-delay residue beyond the common "
        "one), learnt from line-of-sight ranges while the tag moves (LIAS hall: the anchors' constant "
        "parts spread ~5 cm; 3 cm gave lias-moving 10.34 -> 9.33 cm, 5 cm 9.74); 0 = off. A calibration "
        "shrinks it by the share λ it already removed.",
    )
    gate_sigma: float = tunable(
        3.0,
        "σ",
        1.0,
        10.0,
        "innovation gate: a range further than this from the prediction is not applied (docs/positioning.md).",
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
    coast_s: float = tunable(
        2.0,
        "s",
        0.0,
        10.0,
        "filter with a map: a gap in the ranges up to this long (every anchor shadowed by a body, a "
        "crowd, a trolley) is bridged on the IMU: a copy of the particle cloud walks on along the "
        "heading at the wearer's stand/walk state and pace and gives the fixes, their 1σ its spread "
        "and half the walk since the last range (invalid after about a second); ranges that come "
        "back within it take over from there instead of a restart. 0: no coasting (a gap of "
        "max_gap_s restarts the track).",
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

    wall_bias_m_per_m: float = tunable(
        0.5,
        "m/m",
        0.0,
        5.0,
        "map-aware NLOS: a range through a wall reads long by about this much per metre of wall the "
        "floor plan puts on the link (excess delay in the material, (√εr − 1) ≈ 0.5–1.4 for plaster to "
        "concrete, plus a late first path); subtracted from such ranges.",
    )
    wall_bias_max_m: float = tunable(
        0.25,
        "m",
        0.0,
        3.0,
        "cap of that expected wall bias: beyond it the first path is gone and the error is a reflection.",
    )
    wall_sigma_m: float = tunable(
        0.3,
        "m",
        0.0,
        2.0,
        "extra range noise (1σ) of a link the floor plan says crosses 0.5 m of wall or more (less in "
        "proportion): the wall bias varies with the angle, the material and whether the first path "
        "survives at all.",
    )
    max_map_correction_m: float = tunable(
        0.3,
        "m",
        0.05,
        5.0,
        "a filter estimate that had to be moved further than this (or 2× its error estimate) out of a "
        "wall or off-map space is not valid until the ranges agree with the map again.",
    )
    particles: int = tunable(
        300,
        "",
        0,
        5000,
        "particle filter over the map's free space (filter method, with a map): particles per cloud; 0 = "
        "off (the EKF's mean is only projected out of walls). 300 keep a range update near 0.3 ms here.",
    )
    stand_walk_weight: float = tunable(
        0.0,
        "",
        0.0,
        1.0,
        "particle filter: how much the IMU's stand/walk detector (positioning/gait.py) adds to the "
        "particles' stop and set-off rates (0 = nothing: the fixed rates, as without an IMU; "
        "docs/positioning.md 'Standing or walking'); without linear acceleration (old logs, "
        "recordings) it has no effect. Off by default: 1 gave fewer clinic collisions over 200 "
        "trips (43 -> 31) but no more successes, a larger max error (1.01 -> 1.80 m) and on the "
        "lab 200 trips 73 -> 71 %, collisions 6 -> 9.",
    )
    stand_walk_rate_hz: float = tunable(
        0.5,
        "1/s",
        0.0,
        10.0,
        "particle filter: the detector's push: a sure 'walking' adds up to this to the set-off rate, a sure "
        "'standing' to the stop rate (on top of 0.2/s and 0.3/s). 1/s cut fixes over 0.6 m more on 40 "
        "clinic trips (62 -> 37) but raised p90 0.185 -> 0.207 m; 0.5/s: 44, 0.196 m.",
    )
    wall_noise_m: float = tunable(
        0.1,
        "m",
        0.0,
        2.0,
        "particle filter: Gaussian noise (1σ) a link through 0.5 m of wall or more adds to range_sigma_m, "
        "besides its exponential delay (mean wall_bias_m_per_m per metre of wall, up to wall_bias_max_m).",
    )
    outlier_share: float = tunable(
        0.03,
        "",
        0.001,
        0.5,
        "particle filter: share of ranges that are reflections (+0.5..3 m) or otherwise unrelated to the "
        "position; a uniform component of the likelihood, so that one cannot empty the cloud.",
    )
    select_count: int = tunable(
        4,
        "",
        3,
        8,
        'anchors to ask the bridge for (uwb.anchor_select = "map"): DW1000Ranging tracks at most 4.',
    )
    select_radius_m: float = tunable(
        30.0,
        "m",
        3.0,
        200.0,
        "anchors further than this from the estimate are never asked for (the link budget of a DW1000 "
        "at 110 kb/s reaches ~30–40 m in line of sight, much less through walls).",
    )
    select_wall_db: float = tunable(
        5.0,
        "dB",
        0.0,
        60.0,
        "anchor choice: expected signal loss of one wall on the plan (plasterboard ~3–5 dB at 6.5 GHz, "
        "brick ~10): anchors are ranked by 20·log10(distance) plus this per wall.",
    )
    select_max_loss_db: float = tunable(
        42.0,
        "dB",
        0.0,
        100.0,
        "anchor choice: anchors whose expected loss beyond 1 m exceeds this are not asked for (a DW1000 "
        "at 110 kb/s has ~40 dB of margin beyond 1 m; 2 dB more, since one that does not answer is benched).",
    )
    select_retry_s: float = tunable(
        3.0,
        "s",
        0.5,
        60.0,
        "an anchor asked for but not heard within this long is left out of the choice for 10× as long "
        "(the plan said it was in reach; the radio says it is not).",
    )

    def __post_init__(self) -> None:
        check_bounds(self, "positioning")
