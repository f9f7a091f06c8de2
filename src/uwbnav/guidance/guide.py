"""Turn-by-turn voice guidance for a person with ears: fixes, headings and a route in, prompts out.

Clock-free: every input carries its own time ``t`` and :meth:`Guide.tick` lets time pass, so the
live daemon, replay and the simulator run the same logic. The trip is an explicit state machine
(:mod:`uwbnav.guidance.trip_state`); each state has its handler, and each rule its module, in
:mod:`uwbnav.guidance.rules`. The rules:

1. **Right first.** No direction prompt from an invalid or stale fix or a stale heading; when
   either goes missing the user hears "Stop. Position lost." (or "Direction lost") and nothing
   else until the input is back and confirmed. "Arrived" needs several consecutive fixes.
2. **Every prompt takes time.** Guidance asks the speaker's timing when each prompt will have
   been heard (:mod:`uwbnav.guidance.voice`), and times everything from then: the user acts a
   reaction delay after hearing, never after the prompt was decided.
3. **Closed loop.** A turn is ended by a chime given when the *measured* heading, turning on
   at the measured rate for the chime's airtime plus the user's simple reaction delay, reaches
   the target (:mod:`uwbnav.guidance.turn_watch`); no cue is timed blind.
4. **One prompt, one action.** A turn is said with its clock-face direction ("Turn left, to 9
   o'clock."), once; nothing else direction-wise is said while it is carried out.
5. **"Stop." means danger.** It is said only when the walk ahead runs into something within the
   time the word needs to be heard and acted on (:attr:`GuidanceParams.stop_margin_s`), and
   for position or direction loss.
6. **Calm.** A walking user is corrected only when they would otherwise drift off the route or
   head well away from it; re-routing is silent (the next prompt says what to do); sensor and
   system news stays on the status page and in the journal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from uwbnav.frames import bearing_deg, deviation_deg, wrap360
from uwbnav.guidance.catalog import Catalog
from uwbnav.guidance.clearance_probe import ClearanceProbe
from uwbnav.guidance.deviation import COMMANDS
from uwbnav.guidance.motion import Motion
from uwbnav.guidance.params import GuidanceParams
from uwbnav.guidance.reaction import ReactionEstimator
from uwbnav.guidance.route_geometry import RouteGeometry
from uwbnav.guidance.rules import halt, orient, turn, walk
from uwbnav.guidance.rules.after_arrival import watch_after_arrival
from uwbnav.guidance.rules.chime_learning import watch_chime_reaction
from uwbnav.guidance.rules.context import GuideContext, Out, TripProgress
from uwbnav.guidance.rules.health import check_health
from uwbnav.guidance.rules.lookahead import danger_ahead
from uwbnav.guidance.rules.notices import flush_info
from uwbnav.guidance.rules.pacing import pace_mps, walk_off_m
from uwbnav.guidance.rules.progress import track_progress, update_progress
from uwbnav.guidance.rules.prompts import halt as say_halt
from uwbnav.guidance.rules.ways import go_need_m, walk_needed_m
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import ARRIVAL_TONE, PRIORITIES, STOP_TONE, SpeechTiming, Voice, clock_of
from uwbnav.records import Fix, Route, Say

GUIDE_KEYS: tuple[str, ...] = (
    *COMMANDS,
    "turn_left_clock",
    "turn_right_clock",
    "rotate_left_clock",
    "rotate_right_clock",
    "straight_on",
    "stop_turning",
    "stop",
    "arrived",
    "navigating_to",
    "goal_distance",
    "no_route",
    "position_lost",
    "position_back",
    "heading_lost",
    "heading_back",
    "where_am_i",
    "where_am_i_no_heading",
    "position_unknown",
    "nothing_to_repeat",
    "no_destination",
)

#: the handler of each state in which guidance gives directions
_HANDLERS: dict[TripState, Callable[[GuideContext, float, list[Out]], None]] = {
    TripState.ORIENT: orient.step,
    TripState.TURN: turn.step,
    TripState.WALK: walk.step,
    TripState.HALT: halt.step,
}


def spoken_distance_m(d_m: float) -> float:
    """Round a distance the way it is worth saying: half metres below 3 m, whole metres above."""
    if d_m < 3.0:
        return max(0.5, round(d_m * 2.0) / 2.0)
    return float(round(d_m))


class Guide:
    """Guidance for one trip at a time; see the module docstring for the rules."""

    def __init__(self, params: GuidanceParams, catalog: Catalog, lang: str = "en") -> None:
        catalog.require(GUIDE_KEYS, lang)
        self._cat = catalog
        self._lang = lang
        self._c = GuideContext(params, Voice(catalog, lang))

    # -- public API ------------------------------------------------------------------------------
    @property
    def params(self) -> GuidanceParams:
        return self._c.p

    @property
    def context(self) -> GuideContext:
        """The state the rules share (for tests and for tools that look inside a trip)."""
        return self._c

    @property
    def voice(self) -> Voice:
        """What guidance says, and when the person will have heard it."""
        return self._c.voice

    @property
    def motion(self) -> Motion:
        """The user's measured position, heading and motion."""
        return self._c.motion

    @property
    def reaction(self) -> ReactionEstimator:
        """The user's learnt reaction delays, turning rate and pace."""
        return self._c.reaction

    @property
    def probe(self) -> ClearanceProbe:
        """The map's room, as guidance asks it."""
        return self._c.probe

    @property
    def state(self) -> str:
        """``idle`` | ``navigating`` | ``lost`` | ``arrived`` (the trip's detail: :attr:`trip_state`)."""
        if self._c.state.navigating:
            return "navigating"
        return self._c.state.value

    @property
    def trip_state(self) -> TripState:
        """Where the trip is, in the state machine of :mod:`uwbnav.guidance.trip_state`."""
        return self._c.state

    @property
    def last_said(self) -> Say | None:
        """The last thing guidance said."""
        return self._c.voice.last_said

    def clear(self) -> None:
        """Forget the trip (cancel); the user's pose and learnt traits are kept."""
        c = self._c
        c.state = TripState.IDLE
        c.trip = TripProgress()
        c.reset_steering()

    def set_clearance(self, clearance: Callable[[float, float], float] | None) -> None:
        """Give the guide the map's room: ``clearance(x, y)`` = metres to the nearest obstacle."""
        self._c.probe = ClearanceProbe(clearance)

    def set_speech(self, timing: SpeechTiming) -> None:
        """Give the guide the speaker's timing (the navigator's mirror of the speaker)."""
        self._c.voice.timing = timing

    def set_route(self, route: Route, destination_label: str, t: float) -> list[Out]:
        """Start (or re-route) a trip. ``destination_label`` is the spoken name in this language.

        A new trip first says how to face the way (or "go straight"), then where it goes. A new
        route to the same destination (re-route, map change) keeps the trip going silently.
        """
        c = self._c
        out: list[Out] = []
        continuing = c.active and destination_label == c.trip.dest
        try:
            geom = RouteGeometry(route.waypoints) if route.reason != "unreachable" else None
        except ValueError:
            geom = None
        if geom is None:
            self.clear()
            c.voice.say(t, "no_route", out, destination=destination_label)
            return out
        tr = c.trip
        tr.geom, tr.dest = geom, destination_label
        tr.s, tr.xtrack = 0.0, 0.0
        tr.k = geom.index_after(0.0)
        tr.corners_done = set()
        tr.arrive_run = 0
        tr.prev_remaining = None
        tr.off_since = tr.replan_t = None
        if c.motion.pos is not None:
            update_progress(c, c.motion.pos)
        if not continuing:
            tr.callouts = set()
            c.reset_steering()
            tr.lost_reason = None
            c.state = TripState.ORIENT
            tr.pending_info = (
                "navigating_to",
                {"destination": destination_label, "distance": spoken_distance_m(geom.length_m)},
                t,
            )
            self._evaluate(t, out)
            check_health(c, t, out)
            return out
        if c.state == TripState.WALK and not c.motion.walking:
            go = c.steer.go_heard_t
            c.to_orient()
            # a "go" already said is being acted on: the look-ahead must still count them as
            # setting off, or a map change that blocks their way stops them only once it sees
            # them walking -- and if the way it sent them is no longer clear, "Stop." now
            c.steer.go_heard_t = go
            m = c.motion
            pos = m.stand_xy or m.pos
            if go is not None and pos is not None and m.heading is not None:
                walk_m = walk_needed_m(c, pos, m.heading, walk_off_m(c))
                if not c.probe.walk_clear(pos, m.heading, go_need_m(c, pos), walk_m):
                    say_halt(c, t, out)
                    check_health(c, t, out)
                    return out
        # a new route under a turn being carried out: the turn's target is from the old one
        if c.state == TripState.TURN:
            c.to_orient()
        check_health(c, t, out)
        self._evaluate(t, out)
        return out

    def on_fix(self, fix: Fix) -> list[Out]:
        """A position fix. Invalid or implausible fixes never steer; they only count toward loss."""
        c = self._c
        out: list[Out] = []
        t = fix.t
        ok = (
            fix.valid
            and math.isfinite(fix.x_m)
            and math.isfinite(fix.y_m)
            and math.isfinite(fix.error_m)
            and fix.error_m <= c.p.max_fix_error_m
        )
        if not ok:
            c.motion.on_bad_fix(t)
            c.trip.arrive_run = 0
            check_health(c, t, out)
            return out
        c.motion.on_fix(t, fix.x_m, fix.y_m, fix.error_m)
        if c.motion.walking:
            # standing fix noise must not teach a pace. (A pace from a longer baseline, without the
            # slow steps of turns, reads closer to the true one but costs the stops' margin:
            # stress batch 52 -> 39 %, seed 1.)
            c.reaction.on_speed(t, c.motion.speed_mps)
        watch_after_arrival(c, t, out)
        if not c.active:
            return out
        check_health(c, t, out)
        if c.state.navigating:
            track_progress(c, t, out)
        self._evaluate(t, out)
        return out

    def on_heading(self, t: float, bearing_deg: float, feet: str | None = None) -> list[Out]:
        """A heading sample, already rotated into the map frame (compass bearing).

        ``feet``: the helmet's stand/walk state at ``t`` (``standing``, ``walking``, ``unknown``)
        where the IMU gives one; a standing wearer's scattering fixes then raise no alert.
        """
        c = self._c
        out: list[Out] = []
        if feet is not None:
            c.motion.on_feet(t, feet)
        if not math.isfinite(bearing_deg):
            return out  # staleness handling will speak if this goes on
        c.motion.on_heading(t, bearing_deg)
        c.reaction.on_heading(t, wrap360(bearing_deg))
        watch_chime_reaction(c, t)
        watch_after_arrival(c, t, out)
        if c.active:
            check_health(c, t, out)
            self._evaluate(t, out)
        return out

    def tick(self, t: float) -> list[Out]:
        """Time passes: staleness (position/direction lost), repeats, re-route retries."""
        c = self._c
        out: list[Out] = []
        watch_after_arrival(c, t, out)
        if c.active:
            check_health(c, t, out)
            if c.state.navigating and c.trip.replan_t is not None and c.motion.pos is not None:
                track_progress(c, t, out)  # re-ask for a route if none came
            self._evaluate(t, out)
        return out

    def repeat_last(self, t: float) -> list[Say]:
        """Say the last direction again (the hold-select button), else the last thing said."""
        s = self._c.voice.last_said
        if s is None:
            res: list[Out] = []
            self._c.voice.say(t, "nothing_to_repeat", res)
            return [o for o in res if isinstance(o, Say)]
        return [Say(t=t, command=s.command, text=s.text, priority=s.priority, tone=s.tone)]

    def where_am_i(self, t: float) -> list[Say]:
        """Distance to go and the destination's clock direction (12 = straight ahead)."""
        c = self._c
        out: list[Out] = []
        m, g, p = c.motion, c.trip.geom, c.p
        if g is None or not c.active:
            c.voice.say(t, "no_destination", out)
        elif not m.pos_fresh(t, p.lost_confirm_s) or m.pos is None:
            c.voice.say(t, "position_unknown", out)
        else:
            dist = spoken_distance_m(g.remaining_m(m.pos, c.trip.k))
            dest = c.trip.dest
            if m.heading_fresh(t, p.heading_stale_s) and m.heading is not None:
                gx, gy = g.goal
                rel = deviation_deg(bearing_deg(gx - m.pos[0], gy - m.pos[1]), m.heading)
                c.voice.say(t, "where_am_i", out, destination=dest, distance=dist, clock=clock_of(rel))
            else:
                c.voice.say(t, "where_am_i_no_heading", out, destination=dest, distance=dist)
        return [o for o in out if isinstance(o, Say)]

    def snapshot(self) -> dict[str, Any]:
        """JSON-able state for the status page and ``uwbnav check``."""
        c = self._c
        g, m, tr = c.trip.geom, c.motion, c.trip
        remaining = g.remaining_m(m.pos, tr.k) if g is not None and m.pos is not None else None
        w = c.steer.watch
        return {
            "state": self.state,
            "trip_state": c.state.value,
            "destination": tr.dest,
            "waypoint_index": tr.k,
            "waypoints": len(g.points) if g else 0,
            "route_length_m": g.length_m if g else None,
            "remaining_m": remaining,
            "progress_m": tr.s,
            "cross_track_m": tr.xtrack,
            "turn": None if w is None else {"command": w.command, "target_deg": w.target_deg},
            "heading_deg": m.heading,
            "turn_rate_dps": m.rate_dps,
            "position": list(m.pos) if m.pos else None,
            "lost_reason": tr.lost_reason,
            "replan_pending": tr.replan_t is not None,
            "reaction_s": round(c.reaction.delay_s, 2),
            "pace_mps": round(pace_mps(c), 2),
            "last_said": c.voice.last_said.to_dict() if c.voice.last_said else None,
        }

    def phrases(self, destination_labels: list[str]) -> list[tuple[str, str]]:
        """Every ``(command, text)`` this guide can say with fixed values, for pre-rendering."""
        dists = sorted(set(self._c.p.callout_distances_m))
        keys = set(GUIDE_KEYS) - {"navigating_to", "where_am_i", "where_am_i_no_heading"}
        return [
            (k, txt)
            for k, txt in self._cat.renderings(
                self._lang, destination=destination_labels, distance=dists, clock=list(range(1, 13))
            )
            if k in keys
        ]

    # -- the state machine -------------------------------------------------------------------------
    def _evaluate(self, t: float, out: list[Out]) -> None:
        """Decide whether a prompt is due now, in the trip's current state."""
        c = self._c
        g = c.trip.geom
        if not c.state.navigating or g is None:
            return
        m, p = c.motion, c.p
        if not (m.pos_fresh(t, p.lost_confirm_s) and m.heading_fresh(t, p.heading_stale_s)):
            return
        assert m.pos is not None and m.heading is not None
        if c.trip.k == g.last_index and g.distance_to(m.pos, c.trip.k) <= p.arrival_radius_m * p.quiet_share:
            return  # the bearing to a point this close is noise: arrival confirms instead
        # safety in every state: whatever the trip believes, feet that may be moving toward
        # something get "Stop." (a "stop" already said is being carried out)
        if c.state != TripState.HALT and danger_ahead(c, t):
            say_halt(c, t, out)
            return
        if c.trip.arrive_run > 0 and not m.walking:
            return  # standing inside the arrival radius: "Arrived" follows in a fix or two
        _HANDLERS[c.state](c, t, out)
        flush_info(c, t, out)


__all__ = ["ARRIVAL_TONE", "GUIDE_KEYS", "PRIORITIES", "STOP_TONE", "Guide", "Out", "spoken_distance_m"]
