"""Every guidance threshold, declared once with unit, bounds and the reason for its default.

The config loader maps the TOML section ``[guidance]`` onto these fields by name, so the field
names are config keys. docs/guidance.md explains each default against the published guidance for
blind wayfinding (HARDWARE.md §7: Wayfindr, NavCog) and the simulated-walker figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from uwbnav.errors import ConfigError
from uwbnav.tunables import tunable


@dataclass(frozen=True, slots=True)
class GuidanceParams:
    """Tunables of the deviation-to-command mapping, arrival, callouts, off-route and position loss."""

    straight_deg: float = tunable(
        10.0,
        "deg",
        5.0,
        45.0,
        "|deviation| up to this is 'go straight'. HARDWARE.md §7 suggests 15–20° without a slight band; "
        "with one, 10° is where a 10–30° nudge stops overshooting on average, and the drift next to "
        "furniture stays under ~0.18 m per metre walked.",
    )
    slight_deg: float = tunable(
        45.0,
        "deg",
        0.0,
        90.0,
        "|deviation| from straight_deg up to this is 'slight left/right' (0 = off: the paper's Fig. 5 "
        "table): people read 'slight' as 10–30°, so a small correction is not overdone as a full turn.",
    )
    rotate_deg: float = tunable(
        95.0,
        "deg",
        60.0,
        170.0,
        "|deviation| beyond this is 'rotate' (turn on the spot, then wait for 'go straight'): a standing "
        "user told 'turn' turns 30–90° on the spot and sets off, so beyond ~90° a turn always falls "
        "short (HARDWARE.md §7 puts rotate beyond ~120–135° for walking users).",
    )
    hysteresis_deg: float = tunable(
        4.0,
        "deg",
        0.0,
        20.0,
        "a command is kept until the deviation leaves its band by this much: HARDWARE.md §7 asks for "
        "5–10°, enough for BNO055 noise and head sway while walking.",
    )
    anticipation_s: float = tunable(
        1.0,
        "s",
        0.0,
        2.0,
        "while the user turns toward the target, 'go straight' fires this many seconds of turn early: "
        "NavCog users over-rotate ~17° and the stop cue must absorb the reaction time.",
    )
    max_anticipation_deg: float = tunable(
        60.0,
        "deg",
        0.0,
        90.0,
        "cap on that early trigger, so a fast head flick never makes 'go straight' fire far too early.",
    )
    predict_s: float = tunable(
        1.0,
        "s",
        0.0,
        3.0,
        "prompts are decided for where the user will be this long from now (walking on at the measured "
        "speed): people act on a prompt 0.5–1.5 s after hearing it, so the prompt comes that much early.",
    )
    reaction_samples: int = tunable(
        9,
        "prompts",
        0,
        50,
        "the user's own reaction delay is learnt from the last this many turn prompts (time to the "
        "turn's onset, median with predict_s as a prior) and replaces predict_s in the prediction, the "
        "corner stop and the go-straight lead: reaction time is a personal trait. 0 = off.",
    )
    prompt_effect_s: float = tunable(
        2.0,
        "s",
        0.5,
        10.0,
        "a turn prompt counts as in flight this long (reaction up to 1.5 s plus the turn) unless the "
        "turn is seen to start and settle; meanwhile the same request is not repeated or stacked.",
    )
    turning_rate_dps: float = tunable(
        25.0,
        "deg/s",
        5.0,
        180.0,
        "above this heading rate the user is turning: no new prompt until it settles (no pile-up); "
        "head sway while walking stays below it, a deliberate turn is 45–90°/s.",
    )
    rate_tau_s: float = tunable(
        0.25,
        "s",
        0.02,
        2.0,
        "time constant of the heading-rate low-pass: rejects single-sample IMU jitter, still sees a turn "
        "start within a quarter second.",
    )
    settle_s: float = tunable(
        0.5,
        "s",
        0.1,
        5.0,
        "a user who turned after a turn prompt and then stood still this long, short of the target, "
        "hears the prompt again (no need to wait for the full repeat interval).",
    )
    dwell_s: float = tunable(
        0.2,
        "s",
        0.0,
        3.0,
        "a new turn category must hold this long before it is spoken: a glance of the head-mounted IMU "
        "is shorter. 'Go straight' and prompts after a waypoint change skip it.",
    )
    min_gap_s: float = tunable(
        0.8,
        "s",
        0.0,
        10.0,
        "minimum time between two direction prompts (a short prompt takes ~0.6 s to say); the stop cue "
        "'go straight', 'stop', escalations (slight → turn) and safety/arrival messages are exempt.",
    )
    repeat_interval_s: float = tunable(
        5.0,
        "s",
        1.0,
        60.0,
        "a standing turn/rotate command is repeated no more often than this, and only while the user "
        "is not already turning toward the target.",
    )
    reassure_interval_s: float = tunable(
        10.0,
        "s",
        2.0,
        120.0,
        "'go straight' reassurance repeat: Wayfindr Rec 2.0 reassures every ~10 m; at indoor walking "
        "speed (~1 m/s) 10 s is the same order without talking over the room.",
    )
    arrival_radius_m: float = tunable(
        1.0,
        "m",
        0.2,
        3.0,
        "'arrived' inside this distance of the goal: HARDWARE.md §7 suggests 1–1.5 m for ranging noise "
        "and body NLOS; 1 m is within reach of a long cane.",
    )
    arrival_lead_s: float = tunable(
        0.5,
        "s",
        0.0,
        3.0,
        "'arrived' is said this many seconds of walking before the arrival radius: a user stops 0.5–1.5 s "
        "after hearing it, so they come to a halt inside the radius instead of walking on past the goal "
        "(often into the furniture the destination is).",
    )
    arrival_confirm_fixes: int = tunable(
        3,
        "fixes",
        1,
        50,
        "consecutive valid fixes inside the arrival radius before 'arrived' (HARDWARE.md §7: 'for a "
        "couple of updates'), so one noisy fix never ends a trip.",
    )
    pass_radius_m: float = tunable(
        0.5,
        "m",
        0.1,
        3.0,
        "steering moves on to the following waypoint inside this radius (or once the user is past the "
        "waypoint along the path): ~one stride, so corners are not cut into furniture.",
    )
    lookahead_m: float = tunable(
        1.0,
        "m",
        0.2,
        5.0,
        "pure pursuit: guidance steers at the route point this far ahead of the user's projection on "
        "the route, so a sideways drift of e metres is corrected by atan(e / lookahead) as well as a "
        "heading error. About one reaction time of walking.",
    )
    body_radius_m: float = tunable(
        0.25,
        "m",
        0.0,
        1.0,
        "the user's body radius for the look-ahead collision check (the same as planning.body_radius_m).",
    )
    avoid_ahead_s: float = tunable(
        2.0,
        "s",
        0.0,
        10.0,
        "if walking on along the current heading would bring the body within safety_buffer_m of an "
        "obstacle of the map within this time, the correction is said at once (no dwell, no gap). "
        "Beyond stop_ahead_s it only matters if larger: 2.5 s measured no better than 2.0 s (the "
        "nudge was overtaken by the stop), 3 s worse.",
    )
    stop_ahead_s: float = tunable(
        2.0,
        "s",
        0.0,
        10.0,
        "the same check within this time says 'stop' (SAFETY): a user reacting 1.5 s late at 1 m/s "
        "still stops in front of it. 0 = never.",
    )
    safety_buffer_m: float = tunable(
        0.15,
        "m",
        0.0,
        1.0,
        "clearance beyond the body radius the look-ahead check keeps: what the position fix may be off "
        "by sideways most of the time (the fix's 1σ estimate is ~0.18 m), without stopping the user "
        "in every aisle. Simulated: 0.1 m 85.5 %, 0.15–0.2 m 90.5 %, 0.3 m 84 % static success.",
    )
    standing_go_deg: float = tunable(
        20.0,
        "deg",
        0.0,
        90.0,
        "a standing user is sent off with 'go straight' when the heading is within this of the "
        "route's and the walk ahead is clear; further off they are turned on the spot first "
        "('rotate …', ended by a timed 'stop'), so nobody sets off at a guessed angle.",
    )
    sharp_turn_deg: float = tunable(
        60.0,
        "deg",
        0.0,
        180.0,
        "a corner turning more than this gets 'stop' one reaction time before it (0 = never): a walking "
        "turn started 0.5–1.5 s late lands up to a metre wide; standing, the turn is made on the spot.",
    )
    corner_stop_m: float = tunable(
        0.3,
        "m",
        0.0,
        3.0,
        "'stop' for a sharp corner comes when the user is this much plus one reaction time of walking "
        "from it, so most people stop at the corner, few past it.",
    )
    cone_deg: float = tunable(
        15.0,
        "deg",
        0.0,
        60.0,
        "a direction asked for must keep clear even if carried out this far off either way (people "
        "turn to ~±15°): near an obstacle the request leans away from it until the cone is clear.",
    )
    cone_s: float = tunable(
        2.0,
        "s",
        0.0,
        10.0,
        "how far ahead (in walking time, at least 0.7 m/s) the cone must be clear: one reaction time "
        "for the next correction.",
    )
    max_lean_deg: float = tunable(
        60.0,
        "deg",
        0.0,
        90.0,
        "the request leans at most this far from the route's own direction; beyond it the stop "
        "check and a new route take over.",
    )
    callout_distances_m: tuple[float, ...] = tunable(
        (6.0, 3.0),
        "m",
        0.5,
        50.0,
        "remaining route distances announced on approach to the goal: Wayfindr Rec 2.0 announces "
        "features 6 ± 1 m ahead; 3 m is added because the paper's room is only 7.5 m across.",
    )
    turn_callout_m: float = tunable(
        2.0,
        "m",
        0.0,
        10.0,
        "'in N metres, turn left/right' this far before a waypoint with a real turn (0 = off): two "
        "strides of warning before the turn prompt itself.",
    )
    callout_max_delay_s: float = tunable(
        2.0,
        "s",
        0.0,
        10.0,
        "a callout held back by the prompt gap is dropped once it is this old (its distance is stale).",
    )
    off_route_m: float = tunable(
        0.4,
        "m",
        0.3,
        10.0,
        "further than this from the route polyline is off route (a new route from where the user is): "
        "the paper's room has 1.0–1.2 m aisles, so 1 m off route is already inside the furniture; "
        "0.4 m is ~1.5× the fix error's 90th percentile.",
    )
    reroute_m: float = tunable(
        0.25,
        "m",
        0.05,
        5.0,
        "further than this beside the route, where the straight way back to the pursuit point would "
        "pass an obstacle closer than safety_buffer_m, a new route is asked for at once and silently.",
    )
    off_route_confirm_s: float = tunable(
        0.5,
        "s",
        0.0,
        30.0,
        "off route must last this long before a replan is asked for, so one NLOS-biased fix does not "
        "(the positioner's filter already smooths over ~0.5 s).",
    )
    replan_retry_s: float = tunable(
        5.0,
        "s",
        0.5,
        60.0,
        "if no new route arrived this long after a replan request, ask again.",
    )
    stale_fix_s: float = tunable(
        1.5,
        "s",
        0.2,
        30.0,
        "no fix at all for this long: 'stop, position lost'. About 1.5 m of walking at indoor speed.",
    )
    lost_confirm_s: float = tunable(
        1.0,
        "s",
        0.1,
        30.0,
        "only invalid (degraded) fixes for this long: 'stop, position lost'. Shorter than stale_fix_s "
        "because the positioner is telling us positively that it does not know.",
    )
    resume_confirm_fixes: int = tunable(
        3,
        "fixes",
        1,
        50,
        "consecutive valid fixes needed after a loss before guidance resumes ('position found').",
    )
    lost_repeat_s: float = tunable(
        10.0,
        "s",
        2.0,
        120.0,
        "'stop, position lost' is repeated this often while the loss lasts, so the user is not left "
        "wondering whether the device died.",
    )
    heading_stale_s: float = tunable(
        1.0,
        "s",
        0.1,
        30.0,
        "no heading sample for this long: 'stop, direction lost' (no direction can be given without it).",
    )
    max_fix_error_m: float = tunable(
        1.0,
        "m",
        0.05,
        10.0,
        "a fix whose 1σ error estimate exceeds this is treated as degraded even if flagged valid.",
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            lo, hi, unit = f.metadata["min"], f.metadata["max"], f.metadata["unit"]
            if f.name == "callout_distances_m":
                if isinstance(v, str) or not isinstance(v, list | tuple):
                    raise ConfigError(f"guidance.{f.name} must be a list of distances in {unit}, got {v!r}")
                for x in v:
                    if isinstance(x, bool) or not isinstance(x, int | float) or not lo <= x <= hi:
                        raise ConfigError(f"guidance.{f.name} element {x!r} is outside [{lo}, {hi}] {unit}")
                # config gives a list; keep the dataclass hashable and the order canonical (far first)
                object.__setattr__(self, f.name, tuple(sorted((float(x) for x in v), reverse=True)))
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"guidance.{f.name} must be a number in {unit}, got {v!r}")
            if not lo <= v <= hi:
                raise ConfigError(f"guidance.{f.name} = {v!r} is outside [{lo}, {hi}] {unit}")
            if f.type == "int" and v != int(v):
                raise ConfigError(f"guidance.{f.name} = {v!r} must be a whole number of {unit}")
        h = self.hysteresis_deg
        # Bands must stay wider than the hysteresis on both sides, or a command could never be left.
        if not h < self.straight_deg:
            raise ConfigError(
                f"guidance.hysteresis_deg ({h}) must be below straight_deg ({self.straight_deg})"
            )
        if not self.straight_deg + 2 * h < self.rotate_deg:
            raise ConfigError(
                f"guidance.rotate_deg ({self.rotate_deg}) must exceed straight_deg + 2 × hysteresis_deg "
                f"({self.straight_deg + 2 * h})"
            )
        if self.slight_deg > 0 and not self.straight_deg < self.slight_deg < self.rotate_deg - h:
            raise ConfigError(
                f"guidance.slight_deg ({self.slight_deg}) must be 0 (off) or between straight_deg "
                f"({self.straight_deg}) and rotate_deg − hysteresis_deg ({self.rotate_deg - h})"
            )
        if not self.rotate_deg + h < 180.0:
            raise ConfigError(
                f"guidance.rotate_deg + hysteresis_deg must stay below 180°, got {self.rotate_deg + h}"
            )
