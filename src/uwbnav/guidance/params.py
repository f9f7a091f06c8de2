"""Every guidance threshold, declared once with unit, bounds and the reason for its default.

The config loader maps the TOML section ``[guidance]`` onto these fields by name, so the field
names are config keys. docs/guidance.md explains the design they belong to; each field's own
text says why its default is what it is. Grouped by the rule they serve:

* what a direction prompt says (the bands of :func:`uwbnav.guidance.deviation.classify`);
* when a standing user is sent off, and how a turn is ended (the chime);
* when a walking user is corrected, and how corners are announced;
* safety (the look-ahead "Stop.");
* arrival, callouts, re-routing, and position/heading loss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from uwbnav.errors import ConfigError
from uwbnav.tunables import tunable


@dataclass(frozen=True, slots=True)
class GuidanceParams:
    """Tunables of guidance (see the module docstring for the groups)."""

    # -- what a direction prompt says ------------------------------------------------------------
    straight_deg: float = tunable(
        15.0,
        "deg",
        5.0,
        45.0,
        "a walking user heading within this of the way on hears nothing: walking without sight "
        "wobbles ~4° rms and drifts, and a prompt for less would be one every few steps "
        "(wayfinding practice suggests 15–20°).",
    )
    slight_deg: float = tunable(
        40.0,
        "deg",
        0.0,
        135.0,
        "corrections up to this are 'slight left/right' (people turn 5–35° for it; NavCog's slight "
        "band is 22.5–60°); 0 = off, the paper's Fig. 5 table.",
    )
    rotate_deg: float = tunable(
        110.0,
        "deg",
        20.0,
        170.0,
        "beyond this the prompt is 'rotate' (stop and turn on the spot, then wait for the chime); "
        "a 'turn' is read as anything from 40° to 110°, so beyond that it always falls short.",
    )
    hysteresis_deg: float = tunable(
        5.0,
        "deg",
        0.0,
        20.0,
        "a command's band widened by this once it is chosen: BNO055 noise and head sway (5–10°).",
    )
    # -- standing users, and the end of a turn -----------------------------------------------------
    go_deg: float = tunable(
        20.0,
        "deg",
        5.0,
        45.0,
        "a standing user facing within this of a clear way is sent off with 'go straight': a turn on "
        "the spot lands within ±10–20° anyway, and walking corrections take the rest.",
    )
    walk_on_deg: float = tunable(
        45.0,
        "deg",
        0.0,
        90.0,
        "a standing user facing within this of the route's way, along a clear walk, is sent off as "
        "they face and steered while walking: a turn on the spot cannot be ended more finely than "
        "the turning rate times a reaction delay (~60–90°), so a small one lands as far the other side.",
    )
    standing_slight_deg: float = tunable(
        50.0,
        "deg",
        10.0,
        120.0,
        "a standing user who must turn by up to this, where every way a 'slight' may leave them "
        "(5–35°) is clear, hears 'slight …' and sets off; otherwise 'rotate …' (they turn on the "
        "spot and wait for the chime).",
    )
    walk_off_s: float = tunable(
        0.3,
        "s",
        0.0,
        5.0,
        "the walk a standing user is sent on must stay clear for as long as a 'Stop.' takes to be "
        "heard and acted on, plus this.",
    )
    chime_margin_deg: float = tunable(
        5.0,
        "deg",
        0.0,
        30.0,
        "the chime that ends a turn is timed to land this much before the target: stopping a turn "
        "takes a few tenths of a second, and falling short is corrected while walking, an overshoot "
        "may face a wall.",
    )
    turn_start_s: float = tunable(
        3.5,
        "s",
        1.0,
        10.0,
        "a turn not begun this long after its prompt was heard was not taken in: it is said again "
        "(people react within 0.5–2 s).",
    )
    # -- walking users -------------------------------------------------------------------------
    far_way_m: float = tunable(
        5.0,
        "m",
        0.0,
        30.0,
        "a standing user is sent toward the farthest route point within this much of the route "
        "that a body can walk to in a straight line (string pulling): a grid route's short "
        "first legs otherwise end at a wall too soon for a turn prompt",
    )
    lookahead_m: float = tunable(
        1.2,
        "m",
        0.2,
        5.0,
        "pure pursuit: the way on is the bearing to the route point this far ahead, which follows "
        "a bend and pulls a drifting user back (by atan(drift / lookahead)).",
    )
    drift_m: float = tunable(
        0.3,
        "m",
        0.05,
        2.0,
        "a walking user is corrected only when, by the time a correction could take effect, they "
        "would be this far off the route, or heading more than straight_deg off: calm beats exact, "
        "and the route keeps its own margin from obstacles.",
    )
    effect_s: float = tunable(
        1.2,
        "s",
        0.2,
        10.0,
        "after a direction prompt is heard, the user's reaction delay plus this passes before the "
        "next one: a second prompt said while the first is being carried out is carried out late.",
    )
    repeat_interval_s: float = tunable(
        6.0,
        "s",
        1.0,
        60.0,
        "the same direction prompt is said again no sooner than this (NavCog3 repeats an action at "
        "most every 15 s; a standing user without a word for 6 s may walk on by themselves).",
    )
    corner_deg: float = tunable(
        35.0,
        "deg",
        10.0,
        120.0,
        "a route corner sharper than this gets its own turn prompt, timed to be carried out at the "
        "corner; gentler bends are followed by pursuit and an occasional 'slight'.",
    )
    corner_lead_m: float = tunable(
        0.3,
        "m",
        0.0,
        2.0,
        "a corner's turn prompt lands this far before the corner: a walking turn sweeps a radius "
        "of ~0.6 m at half pace.",
    )
    # -- safety ------------------------------------------------------------------------------------
    body_radius_m: float = tunable(
        0.25,
        "m",
        0.1,
        1.0,
        "the user's body as a circle (the planner's inflation radius, planning.body_radius_m).",
    )
    safety_buffer_m: float = tunable(
        0.1,
        "m",
        0.0,
        1.0,
        "clearance beyond the body radius the look-ahead keeps: about the fix error's 1σ sideways, "
        "without stopping the user in every aisle.",
    )
    lookahead_spread_deg: float = tunable(
        0.0,
        "deg",
        0.0,
        20.0,
        "the look-ahead also checks the walk this far either side of the measured heading (0 = the "
        "heading alone): a walk without sight wobbles by a few degrees, and one ray along the "
        "heading meets a corner beside the way only once the wobble swings onto it, too late for a "
        "stop. A caution setting: 2 deg halved collisions in simulated trips but added stops and "
        "time, and in a small room the goal notice is no longer said (docs/guidance.md, tried "
        "table), so it is off by default",
    )
    stop_margin_s: float = tunable(
        0.5,
        "s",
        0.0,
        5.0,
        "'Stop.' is said when the walk ahead, at the user's pace, runs into something within the "
        "time the word takes to be heard and acted on plus this (coming to a halt takes 0.2–0.5 s).",
    )
    cone_deg: float = tunable(
        15.0,
        "deg",
        0.0,
        45.0,
        "a direction asked for must stay clear even if carried out this far off (people carry a "
        "direction out to within ~15°).",
    )
    cone_s: float = tunable(2.0, "s", 0.0, 10.0, "… for this long of walking at the user's pace.")
    max_lean_deg: float = tunable(
        60.0, "deg", 0.0, 120.0, "the safe way may lean at most this far from the pursuit bearing."
    )
    # -- arrival, callouts, route ------------------------------------------------------------------
    arrival_radius_m: float = tunable(
        1.0,
        "m",
        0.3,
        5.0,
        "'arrived' once the user stands, or will stop, inside this distance of the goal: 1–1.5 m for "
        "ranging noise and body NLOS (audio wayfinding practice), within reach of a long cane.",
    )
    arrival_confirm_fixes: int = tunable(
        3,
        "fixes",
        1,
        20,
        "consecutive valid fixes that must agree before 'arrived' (one noisy fix never ends a trip).",
    )
    arrived_watch_s: float = tunable(
        10.0,
        "s",
        0.0,
        60.0,
        "after 'arrived' is heard, someone still walking (beyond the fixes' scatter) toward something "
        "hears the alert for this long: one who missed the arrival walks on into what lies beyond the "
        "goal. It ends once they are seen standing; 0 turns it off.",
    )
    pass_radius_m: float = tunable(
        0.5, "m", 0.05, 3.0, "standing this close to a waypoint passes it: the next leg is the one to follow."
    )
    callout_distances_m: tuple[float, ...] = tunable(
        (6.0,),
        "m",
        0.5,
        50.0,
        "remaining distances announced once on approach (Wayfindr Rec 2.0: 6 ± 1 m ahead); one is "
        "enough to say the end is near without talking over the room.",
    )
    off_route_m: float = tunable(
        0.6,
        "m",
        0.1,
        10.0,
        "further than this from the route for off_route_confirm_s: a new route from where the user "
        "is, without a word (the next prompt says what to do; NavCog calls off-route only beyond 6 m).",
    )
    off_route_confirm_s: float = tunable(
        1.0,
        "s",
        0.0,
        10.0,
        "how long the user must be off route before re-routing (one noisy fix never re-routes).",
    )
    replan_retry_s: float = tunable(
        5.0, "s", 0.5, 60.0, "a re-route not answered by a new route is asked for again after this."
    )
    # -- position and heading loss -------------------------------------------------------------------
    stale_fix_s: float = tunable(
        1.5, "s", 0.2, 30.0, "no fix at all for this long: 'Stop. Position lost.' (about 1.5 m of walking)."
    )
    lost_confirm_s: float = tunable(
        1.0,
        "s",
        0.1,
        30.0,
        "only invalid fixes for this long: 'Stop. Position lost.' (the positioner says it does not know).",
    )
    resume_confirm_fixes: int = tunable(
        3, "fixes", 1, 50, "consecutive valid fixes before guidance resumes after a loss."
    )
    lost_repeat_s: float = tunable(
        15.0,
        "s",
        2.0,
        300.0,
        "while lost, the loss is said again at most this often (calm, but not forgotten).",
    )
    heading_stale_s: float = tunable(
        1.0, "s", 0.1, 30.0, "no heading for this long: 'Stop. Direction lost.' (no direction can be given)."
    )
    max_fix_error_m: float = tunable(
        1.0,
        "m",
        0.05,
        10.0,
        "a fix whose 1σ error estimate exceeds this is treated as degraded even if flagged valid.",
    )

    # -- the guide's finer rules (each one's reason beside it) ------------------------------------
    nominal_speed_mps: float = tunable(
        0.7,
        "m/s",
        0.0,
        10.0,
        "a standing user is taken to set off at about this pace until their own is learnt (indoor walking without sight: 0.4–1.0 m/s).",
    )
    brisk_mps: float = tunable(
        1.0,
        "m/s",
        0.0,
        10.0,
        "safety assumes at least this pace until the user's own is learnt: the fast end of indoor walking without sight.",
    )
    safe_delay_prior_s: float = tunable(
        1.6,
        "s",
        0.0,
        16.0,
        "safety assumes a reaction this slow until two of the user's own have been measured (people react 0.5–2 s late; a stop that lands late is a collision).",
    )
    slight_read_min_deg: float = tunable(
        5.0,
        "deg",
        0.0,
        180.0,
        "the least a person turns for 'slight': a nudge (people read it as 5–35°).",
    )
    slight_read_max_deg: float = tunable(
        35.0,
        "deg",
        0.0,
        180.0,
        "the most a person turns for 'slight': a third of a right angle. A standing 'slight' is given only where every heading in this fan is clear.",
    )
    slight_typical_min_deg: float = tunable(
        10.0,
        "deg",
        0.0,
        180.0,
        "after tries in a tight spot the fan checked for a standing 'slight' shrinks to what most people turn for it, from this",
    )
    slight_typical_max_deg: float = tunable(
        30.0,
        "deg",
        0.0,
        180.0,
        "... to this (the upper end of what most people turn for 'slight').",
    )
    turn_error_deg: float = tunable(
        15.0,
        "deg",
        0.0,
        180.0,
        "how far off its target a turn on the spot ended by the chime may land (a reaction's spread at the turning rate): the way aimed at keeps this much clear either side where there is room.",
    )
    go_min_m: float = tunable(
        0.6,
        "m",
        0.0,
        10.0,
        "a walk off shorter than this is not worth a 'go'.",
    )
    go_spread_deg: float = tunable(
        5.0,
        "deg",
        0.0,
        180.0,
        "a standing user sets off within this either side of the heading measured (IMU error ~1.5° and the wobble and veer of the first steps): the walk off must be clear over that spread.",
    )
    search_deg: float = tunable(
        90.0,
        "deg",
        0.0,
        180.0,
        "a clear way for a standing user is searched this far either side of the route's way.",
    )
    locate_window_m: float = tunable(
        1.5,
        "m",
        0.0,
        15.0,
        "progress along the route is searched this far around the current one (plus the look-ahead): a fix never jumps the user to another leg.",
    )
    quiet_share: float = tunable(
        0.5,
        "",
        0.0,
        1.0,
        "no direction prompts inside this share of the arrival radius of the goal: the bearing to a point that close is noise, and arrival confirms instead.",
    )
    danger_buffer_m: float = tunable(
        0.05,
        "m",
        0.0,
        10.0,
        "the look-ahead safety check keeps the body this much clear of things beyond its radius (fix noise).",
    )
    relax_every: int = tunable(
        2,
        "prompts",
        1,
        20,
        "every this many standing prompts without setting off, the walk-off check settles for a little less room (never less than the safety check keeps); at once when no way within search_deg is clear at the present level.",
    )
    setoff_grace_s: float = tunable(
        2.0,
        "s",
        0.0,
        20.0,
        "a user told 'go' who still stands this long after they could have set off (a reaction after hearing it) did not take it in: look again.",
    )
    halt_settle_s: float = tunable(
        0.6,
        "s",
        0.0,
        10.0,
        "a halt is complete this long after the user's simple reaction to 'Stop.' (stopping takes a few tenths of a second).",
    )
    stopped_dps: float = tunable(
        15.0,
        "deg/s",
        0.0,
        150.0,
        "a turn has stopped when the heading moves slower than this over stop_window_s (the smoothed rate lags half a second).",
    )
    stop_window_s: float = tunable(
        0.4,
        "s",
        0.0,
        10.0,
        "the window over which a turn's end (and a chime's reaction) is judged.",
    )
    bend_span_m: float = tunable(
        1.0,
        "m",
        0.0,
        10.0,
        "a corner's turn is measured over this much route either side of it: the zig-zag of a grid route is not a corner.",
    )
    expected_slack_m: float = tunable(
        0.15,
        "m",
        0.0,
        10.0,
        "an obstacle this little short of the next corner (or the goal) is the one beyond it, which the route's own prompt handles.",
    )
    corner_late_share: float = tunable(
        0.6,
        "",
        0.0,
        1.0,
        "a corner closer than this share of the walk its turn prompt needs can no longer be turned at: what lies beyond it is then a danger like any other.",
    )
    info_max_wait_s: float = tunable(
        15.0,
        "s",
        0.0,
        150.0,
        "a notice (distance to go) not said this long after it became due is dropped: it was news then, not now.",
    )
    halt_time_s: float = tunable(
        0.4,
        "s",
        0.0,
        10.0,
        "the time a walking user takes to come to a halt, for the look-ahead (0.2–0.5 s measured in people).",
    )

    self_start_mps: float = tunable(
        0.4,
        "m/s",
        0.1,
        2.0,
        "a user told how to face who is measured walking faster than this has set off by themselves: their walk is guided instead (slower is the shuffle of a turn on the spot).",
    )
    urgent_stop_share: float = tunable(
        1.5,
        "",
        0.0,
        5.0,
        "something the route does not explain within this many stop distances is corrected at once, without waiting for the last correction's effect (farther, the correction waits its turn).",
    )
    fix_gap_s: float = tunable(
        0.3,
        "s",
        0.05,
        5.0,
        "no fix for longer than this (two or three missed at the usual 8 a second): the look-ahead counts the walk since the last one, and the route explains nothing ahead (its turns and 'arrived' cannot be timed blind). A radio outage left a lab walker's last fix 2.5 m before a wall; 'position lost' a second later landed too late.",
    )
    stand_settle_s: float = tunable(
        1.0,
        "s",
        0.0,
        10.0,
        "next to something (less room than the body and its buffer), a standing user is sent off only once their fixes since they stopped span this long (at most twice this is waited): the fixes just after a stop can be 0.1-0.3 m off, which there decides between a clear walk and one into it; 0 = off.",
    )
    stand_wait_s: float = tunable(
        3.0,
        "s",
        0.0,
        30.0,
        "after 'Stop.' the trip waits at most this beyond the person's reaction delay for them to stand, then goes on from where they are (the look-ahead still guards them).",
    )
    corner_horizon_m: float = tunable(
        6.0,
        "m",
        1.0,
        50.0,
        "corners further along the route than this are not looked at yet: a turn prompt is said a few metres before its corner at walking pace.",
    )
    danger_horizon_s: float = tunable(
        6.0,
        "s",
        1.0,
        30.0,
        "the look-ahead checks this many seconds of walking at the person's pace: beyond the longest stop distance (2–3 s) with room for the route's own prompts.",
    )
    goal_walk_share: float = tunable(
        0.5,
        "",
        0.0,
        1.0,
        "near the end of the route, a standing user sent along a line that passes within this share of the "
        "arrival radius of the goal needs a clear walk only to the line's point nearest the goal, "
        "not the whole walk off: 'arrived' stops them first. A goal just inside a doorway with "
        "furniture beyond it (a meeting room) otherwise offers no way clear for the walk off, and "
        "people were turned to and fro in front of the door until the trip timed out.",
    )
    arrival_speed_cap_mps: float = tunable(
        1.5,
        "m/s",
        0.3,
        3.0,
        "a walker's speed counts at most this when judging where they will stop for 'arrived': a faster reading is fix noise and would call arrival from too far.",
    )
    callout_clear_m: float = tunable(
        1.0,
        "m",
        0.0,
        10.0,
        "a goal distance is called out only this much beyond the arrival radius: nearer, arrival itself follows within a couple of steps.",
    )
    walk_turn_dps: float = tunable(
        45.0,
        "deg/s",
        5.0,
        360.0,
        "how fast people turn as they walk (about half their rate on the spot): with the chime's airtime and a simple reaction, the least a walking turn the chime ends can be.",
    )
    turn_read_min_deg: float = tunable(
        30.0,
        "deg",
        0.0,
        180.0,
        "the least a person turns for 'turn left/right' by their own judgement (a bend: people read it as 30-110 deg): a walking turn at a corner is given only where every amount from this on is clear.",
    )
    rotation_floor_extra_deg: float = tunable(
        8.0,
        "deg",
        0.0,
        45.0,
        "the smallest turn on the spot a chime can end is the turning rate times the chime and a simple reaction, plus this (the heading's noise and the chime's own onset).",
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
