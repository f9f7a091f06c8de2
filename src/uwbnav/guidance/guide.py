"""Turn-by-turn voice guidance: fixes, map headings and a route in, prompts and replan requests out.

Clock-free: every input carries its own time ``t`` and :meth:`Guide.tick` lets time pass, so the
live daemon, replay and the simulator run the same logic. The rules, in order of importance:

1. **Right first.** No prompt is derived from an invalid or stale fix or a stale heading; when
   either goes missing the user hears "Stop. Position lost." (or "Direction lost") and nothing
   else until the input is back and confirmed. "Arrived" needs several consecutive fixes inside
   the arrival radius on the final leg.
2. **Safe.** With the map's clearance (:meth:`Guide.set_clearance`) guidance looks ahead along the
   user's heading: a direction is only asked for if it stays clear even when carried out ~15°
   off; an obstacle within ``stop_ahead_s`` of walking gets "Stop.", and then a new route from
   where the user stands. Drifting beside the route where the way back is not clear, too.
3. **Ahead of the user.** People act on a prompt 0.5–1.5 s after hearing it, so prompts are
   decided for where the user will be one reaction time from now, steering at a point a look-ahead
   distance further along the route (pure pursuit); sharp corners are taken standing.
4. **Calm.** One prompt at a time: a turn prompt is not followed by another until it was carried
   out (people do them in the order heard, so a second one only lands late); a new category must
   hold for ``dwell_s``; while the user turns only the stop cue "go straight" is said, early by
   the predicted reaction-time overshoot (NavCog users over-rotate ~17°, HARDWARE.md §7).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any

from uwbnav.frames import bearing_deg, deviation_deg, heading_vector, wrap180, wrap360
from uwbnav.guidance.actions import ReplanRequest
from uwbnav.guidance.catalog import Catalog
from uwbnav.guidance.deviation import (
    COMMANDS,
    GO_STRAIGHT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
    SLIGHT_LEFT,
    SLIGHT_RIGHT,
    TURN_LEFT,
    TURN_RIGHT,
    classify,
    direction_of,
)
from uwbnav.guidance.params import GuidanceParams
from uwbnav.guidance.reaction import ReactionEstimator
from uwbnav.guidance.route_geometry import RouteGeometry
from uwbnav.guidance.spot_turn import SpotTurn
from uwbnav.guidance.stand_point import StandPoint
from uwbnav.records import Fix, Priority, Route, Say

Out = Say | ReplanRequest

# Says whose command is not listed here are INFO.
PRIORITIES: dict[str, Priority] = {
    "stop": Priority.SAFETY,
    "position_lost": Priority.SAFETY,
    "heading_lost": Priority.SAFETY,
    "arrived": Priority.ARRIVAL,
    **{c: Priority.TURN for c in COMMANDS},
}

GUIDE_KEYS: tuple[str, ...] = (
    *COMMANDS,
    "stop",
    "arrived",
    "navigating_to",
    "goal_distance",
    "turn_ahead_left",
    "turn_ahead_right",
    "off_route",
    "route_changed",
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

_NEG_INF = -math.inf
_RATE_GAP_S = 0.5  # heading samples further apart than this do not give a turn rate
_SLIGHT_EXPECTED_DEG = 20.0  # what a "slight" nudge turns on average (people: 10–30°)
_SPEED_BASELINE_S = 0.6
_STANDING_MPS = 0.2  # slower than this over the speed baseline: standing (fix noise reads ~0.1 m/s)
_RAY_STEP_M = 0.05  # look-ahead sampling along a ray (half a map cell)
_NOMINAL_SPEED_MPS = 0.7  # a standing user sets off at about this speed
_BRISK_MPS = 1.0  # the fast end of indoor walking without sight (0.4–1.0 m/s): safe until learnt
_CORNER_STOP_AGAIN_M = 1.0  # a corner stop needs this much walking since the last stop
_WALKING_MPS = 0.3  # faster than this: walking (the slowest walkers do 0.4 m/s)  # the walking speed is measured over this much fix history
_NOT_TURNED_DEG = 5.0  # a turn on the spot that moved the heading less than this was not made
_LEARN_ROTATION_DEG = 40.0  # a turn on the spot this long reaches the person's own rate
_STOP_JITTER_S = 0.3  # a "stop" has surely taken effect this long after the user's usual delay
_SPOT_TRIES_RELAX = 2  # every this many turns on the spot in a row, the go check relaxes a step
_GO_LAST_BUFFER_M = 0.05  # the last step: the body plus this
_GO_MIN_M = 0.6  # "go straight" from standing needs at least this much clear walk
_HOP_MIN_M = 0.3  # a timed hop walks at least this far (about a step); shorter is not worth it
_HOP_JITTER_S = 0.15  # how much one reaction delay of a person varies from prompt to prompt
_SEE_WALK_S = 0.6  # from setting off to a speed guidance can measure (its speed baseline)
_GO_SPREAD_DEG = 6.0  # a standing user sets off within this of the heading measured
_STAND_MIN_FIXES = 3  # a standing position needs this many fixes before it replaces the last fix
_GO_SEARCH_STEPS = 18  # a clear way off is searched up to 18 × 5° = 90° either side of the route's
_QUIET_SHARE = 0.5  # no direction prompts within this share of the arrival radius of the goal
_LOCATE_WINDOW_M = 1.5  # progress is searched this far around the current one (plus the look-ahead)


def spoken_distance_m(d_m: float) -> float:
    """Round a distance the way it is worth saying: half metres below 3 m, whole metres above."""
    if d_m < 3.0:
        return max(0.5, round(d_m * 2.0) / 2.0)
    return float(round(d_m))


class Guide:
    """Guidance for one trip at a time; see the module docstring for the rules."""

    def __init__(self, params: GuidanceParams, catalog: Catalog, lang: str = "en") -> None:
        catalog.require(GUIDE_KEYS, lang)
        self._p = params
        self._cat = catalog
        self._lang = lang
        # Device state outlives trips: the last heading and fix stay known between routes.
        self._heading: float | None = None
        self._heading_t: float | None = None
        self._rate_dps = 0.0
        self._speed_mps = 0.0
        self._pos: tuple[float, float] | None = None
        self._pos_t: float | None = None  # last valid fix
        self._fix_t: float | None = None  # last fix of any quality
        self._valid_run = 0
        self._clearance: Callable[[float, float], float] | None = None
        self._standing_believed = True
        self._hist: deque[tuple[float, float, float]] = deque()  # (t, x, y) of the last second
        self._stand = StandPoint()
        # the user, learnt across trips: reaction delay and cruising speed
        self.reaction = ReactionEstimator(
            prior_s=params.predict_s, window=params.reaction_samples, prior_speed_mps=_NOMINAL_SPEED_MPS
        )
        self.last_said: Say | None = None
        self.clear()

    # -- public API ------------------------------------------------------------------------------
    @property
    def params(self) -> GuidanceParams:
        return self._p

    @property
    def state(self) -> str:
        """``idle`` | ``navigating`` | ``lost`` | ``arrived``."""
        return self._state

    def clear(self) -> None:
        """Forget the trip (cancel); heading and position knowledge are kept."""
        self._state = "idle"
        self._geom: RouteGeometry | None = None
        self._dest = ""
        self._k = 0
        self._s = 0.0  # progress along the route (arc length, m), never backwards
        self._xtrack = 0.0  # signed distance from the route (> 0 = right of it)
        self._arrive_run = 0
        self._goal_done: set[float] = set()
        self._turn_done: set[int] = set()
        self._prev_remaining: float | None = None
        self._prev_turn_dist: float | None = None
        self._pending: tuple[str, float, float] | None = None  # (key, distance, since)
        self._off_since: float | None = None
        self._replan_t: float | None = None
        self._reroute_t = _NEG_INF
        self._halt_xy: tuple[float, float] | None = None  # where the last "stop" was said
        self._spot_tries = 0  # turns on the spot since the user last set off
        # the way a standing user is being turned to: (bearing, clear walk it was chosen for)
        self._go_target: tuple[float, float] | None = None
        self._lost_reason: str | None = None
        self._lost_said_t = _NEG_INF
        self._last_prompt_t = _NEG_INF
        self._last_direction_t = _NEG_INF
        self._dev: float | None = None
        self._reset_steering()

    def set_clearance(self, clearance: Callable[[float, float], float] | None) -> None:
        """Give the guide the map's room: ``clearance(x, y)`` = metres to the nearest obstacle.

        With it, guidance looks ahead along the user's heading and corrects at once, or says
        "stop", before the body would touch something (``avoid_ahead_s``, ``stop_ahead_s``).
        ``None`` turns the check off (pure route following).
        """
        self._clearance = clearance

    def set_route(self, route: Route, destination_label: str, t: float) -> list[Out]:
        """Start (or re-route) a trip. ``destination_label`` is the spoken name in this language.

        A new trip says the orientation prompt first (the direction to face), then where it goes
        and how far. A new route to the same destination (off-route replan, map change) keeps the
        trip going and says "the route has changed" for a map change.
        """
        out: list[Out] = []
        continuing = self._state in ("navigating", "lost") and destination_label == self._dest
        try:
            geom = RouteGeometry(route.waypoints) if route.reason != "unreachable" else None
        except ValueError:
            geom = None
        if geom is None:
            self.clear()
            self._say(t, "no_route", out, destination=destination_label)
            return out
        stay_lost = continuing and self._state == "lost"
        self._geom, self._dest = geom, destination_label
        self._s, self._xtrack = 0.0, 0.0
        self._k = geom.index_after(0.0)
        if self._pos is not None:
            self._update_progress(self._pos)
        # a silent re-route (drift, after a stop) keeps the standing prompt; a new trip, a map
        # change or an announced off-route replan starts the direction prompts afresh
        fresh = not continuing or route.reason in ("map_change", "off_route")
        if fresh:
            self._reset_steering()
            self._go_target = None
        if not continuing:
            self._standing_believed = True  # the trip starts with the user standing at the button
        self._arrive_run = 0
        self._goal_done, self._turn_done = set(), set()
        self._prev_remaining = self._prev_turn_dist = None
        self._pending = None
        self._off_since = self._replan_t = None
        if not stay_lost:
            self._state = "navigating"
            self._lost_reason = None
        if self._state == "navigating" and self._pos is not None:
            self._track_progress(t, out)
        self._evaluate(t, out, force=fresh)
        if not continuing:
            self._say(
                t,
                "navigating_to",
                out,
                destination=destination_label,
                distance=spoken_distance_m(geom.length_m),
            )
        elif route.reason == "map_change":
            self._say(t, "route_changed", out)
        self._check_health(t, out)
        return out

    def on_fix(self, fix: Fix) -> list[Out]:
        """A position fix. Invalid or implausible fixes never steer; they only count toward loss."""
        out: list[Out] = []
        t = fix.t
        self._fix_t = t
        ok = (
            fix.valid
            and math.isfinite(fix.x_m)
            and math.isfinite(fix.y_m)
            and math.isfinite(fix.error_m)
            and fix.error_m <= self._p.max_fix_error_m
        )
        if not ok:
            self._valid_run = 0
            self._arrive_run = 0
            self._check_health(t, out)
            return out
        if self._pos is not None and self._pos_t is not None and 0.0 < t - self._pos_t <= 1.0:
            dt = t - self._pos_t
            v = math.hypot(fix.x_m - self._pos[0], fix.y_m - self._pos[1]) / dt
            alpha = 1.0 - math.exp(-dt / 1.0)  # ~1 s smoothing: fix noise over 0.1 s is ~1 m/s
            self._speed_mps += alpha * (min(v, 2.5) - self._speed_mps)
        self._pos = (fix.x_m, fix.y_m)
        self._pos_t = t
        self._hist.append((t, fix.x_m, fix.y_m))
        while self._hist and t - self._hist[0][0] > _SPEED_BASELINE_S:
            self._hist.popleft()
        v = self._walk_speed_mps()
        self.reaction.on_speed(t, v)
        if v < _WALKING_MPS:
            # fix noise alone reads 0.1–0.2 m/s over the speed baseline; a real walk-off also
            # moves the fix past the stand point's jump distance within a second
            self._stand.add(t, fix.x_m, fix.y_m)
        else:
            self._stand.reset()
        self._valid_run += 1
        if self._state not in ("navigating", "lost"):
            return out
        self._check_health(t, out)
        if self._state == "navigating":
            self._track_progress(t, out)
        self._evaluate(t, out)
        self._flush_callout(t, out)
        return out

    def on_heading(self, t: float, bearing_deg: float) -> list[Out]:
        """A heading sample, already rotated into the map frame (compass bearing)."""
        out: list[Out] = []
        if not math.isfinite(bearing_deg):
            return out  # staleness handling will speak if this goes on
        b = wrap360(bearing_deg)
        if self._heading is not None and self._heading_t is not None:
            dt = t - self._heading_t
            if 0.0 < dt <= _RATE_GAP_S:
                inst = wrap180(b - self._heading) / dt
                alpha = 1.0 - math.exp(-dt / self._p.rate_tau_s)
                self._rate_dps += alpha * (inst - self._rate_dps)
            elif dt > _RATE_GAP_S:
                self._rate_dps = 0.0
        self._heading, self._heading_t = b, t
        self.reaction.on_heading(t, b)
        if abs(self._rate_dps) > self._p.turning_rate_dps:
            self._turned_since_prompt = True
            self._still_since = None
        elif self._still_since is None:
            self._still_since = t
        if self._state in ("navigating", "lost"):
            self._check_health(t, out)
            self._evaluate(t, out)
            self._flush_callout(t, out)
        return out

    def tick(self, t: float) -> list[Out]:
        """Time passes: staleness (position/direction lost), standing-command repeats, retries."""
        out: list[Out] = []
        if self._state in ("navigating", "lost"):
            self._check_health(t, out)
            if self._state == "navigating" and self._replan_t is not None and self._pos is not None:
                self._track_progress(t, out)  # re-ask for a route if none came
            self._evaluate(t, out)
            self._flush_callout(t, out)
        return out

    def repeat_last(self, t: float) -> list[Say]:
        """Say the current instruction again (recomputed while navigating), else the last one."""
        out: list[Out] = []
        self._evaluate(t, out, force=True)
        says = [o for o in out if isinstance(o, Say)]
        if says:
            return says
        if self._state == "navigating" and self._announced is not None:
            res: list[Out] = []
            self._say(t, self._announced, res)  # mid-manoeuvre: the instruction being carried out
            return [o for o in res if isinstance(o, Say)]
        if self.last_said is not None:
            s = self.last_said
            return [Say(t=t, command=s.command, text=s.text, priority=s.priority)]
        res: list[Out] = []
        self._say(t, "nothing_to_repeat", res)
        return [o for o in res if isinstance(o, Say)]

    def where_am_i(self, t: float) -> list[Say]:
        """Distance to go and the destination's clock direction (12 = straight ahead)."""
        out: list[Out] = []
        if self._geom is None or self._state not in ("navigating", "lost"):
            self._say(t, "no_destination", out)
        elif not self._pos_fresh(t):
            self._say(t, "position_unknown", out)
        else:
            assert self._pos is not None
            dist = spoken_distance_m(self._geom.remaining_m(self._pos, self._k))
            if self._heading_fresh(t):
                assert self._heading is not None
                gx, gy = self._geom.goal
                rel = wrap360(bearing_deg(gx - self._pos[0], gy - self._pos[1]) - self._heading)
                clock = round(rel / 30.0) % 12 or 12
                self._say(t, "where_am_i", out, destination=self._dest, distance=dist, clock=clock)
            else:
                self._say(t, "where_am_i_no_heading", out, destination=self._dest, distance=dist)
        return [o for o in out if isinstance(o, Say)]

    def snapshot(self) -> dict[str, Any]:
        """JSON-able state for the status page and ``uwbnav check``."""
        g = self._geom
        remaining = g.remaining_m(self._pos, self._k) if g is not None and self._pos is not None else None
        return {
            "state": self._state,
            "destination": self._dest,
            "waypoint_index": self._k,
            "waypoints": len(g.points) if g else 0,
            "route_length_m": g.length_m if g else None,
            "remaining_m": remaining,
            "deviation_deg": self._dev,
            "progress_m": self._s,
            "cross_track_m": self._xtrack,
            "command": self._cmd,
            "announced": self._announced,
            "heading_deg": self._heading,
            "turn_rate_dps": self._rate_dps,
            "position": list(self._pos) if self._pos else None,
            "lost_reason": self._lost_reason,
            "replan_pending": self._replan_t is not None,
            "last_said": self.last_said.to_dict() if self.last_said else None,
        }

    def phrases(self, destination_labels: list[str]) -> list[tuple[str, str]]:
        """Every ``(command, text)`` this guide can say with fixed values, for pre-rendering.

        Left out: route-length and where-am-I distances, which vary per trip (live synthesis).
        """
        dists = sorted({*self._p.callout_distances_m, self._p.turn_callout_m} - {0.0})
        keys = set(GUIDE_KEYS) - {"navigating_to", "where_am_i", "where_am_i_no_heading"}
        return [
            (k, txt)
            for k, txt in self._cat.renderings(self._lang, destination=destination_labels, distance=dists)
            if k in keys
        ]

    # -- internals -------------------------------------------------------------------------------
    def _reset_steering(self) -> None:
        self._cmd: str | None = None
        self._cmd_since = _NEG_INF
        self._announced: str | None = None
        self._announced_t = _NEG_INF
        self._halt_t: float | None = None  # "stop" said: wait for the user to stand
        self._halt_replan = False
        self._flight: str | None = None  # a turn prompt said and not yet carried out
        self._flight_t = _NEG_INF
        self._spot: SpotTurn | None = None  # a turn on the spot waiting for its "stop"
        self._halt_spot: SpotTurn | None = None  # the turn on the spot the pending "stop" ends
        self._turned_since_prompt = False
        self._still_since: float | None = None
        self._setoff_t: float | None = None  # "go straight" said to a standing user, not yet walking
        self._hop_stop_t: float | None = None  # a timed hop: when its "stop" is due

    def _pos_fresh(self, t: float) -> bool:
        return self._pos_t is not None and t - self._pos_t <= self._p.lost_confirm_s

    def _heading_fresh(self, t: float) -> bool:
        return self._heading_t is not None and t - self._heading_t <= self._p.heading_stale_s

    def _loss_reason(self, t: float) -> str | None:
        p = self._p
        if self._fix_t is None or t - self._fix_t > p.stale_fix_s:
            return "position"
        if self._pos_t is None or t - self._pos_t > p.lost_confirm_s:
            return "position"
        if not self._heading_fresh(t):
            return "heading"
        return None

    def _say(self, t: float, key: str, out: list[Out], **fields: Any) -> Say:
        s = Say(
            t=t,
            command=key,
            text=self._cat.text(key, self._lang, **fields),
            priority=PRIORITIES.get(key, Priority.INFO),
        )
        out.append(s)
        self.last_said = s
        self._last_prompt_t = t
        return s

    def _check_health(self, t: float, out: list[Out]) -> None:
        if self._state not in ("navigating", "lost"):
            return
        reason = self._loss_reason(t)
        if self._state == "navigating":
            if reason is not None:
                self._state = "lost"
                self._lost_reason = reason
                self._lost_said_t = t
                self._valid_run = 0
                self._arrive_run = 0
                self._pending = None
                self._reset_steering()
                self._say(t, f"{reason}_lost", out)
            return
        # lost
        if reason is None:
            if self._lost_reason == "heading" or self._valid_run >= self._p.resume_confirm_fixes:
                back = f"{self._lost_reason}_back"
                self._state = "navigating"
                self._lost_reason = None
                self._reset_steering()  # the next evaluation speaks the direction at once
                self._prev_remaining = self._prev_turn_dist = None
                self._say(t, back, out)
            return
        if reason != self._lost_reason:
            self._lost_reason = reason
            self._lost_said_t = t
            self._say(t, f"{reason}_lost", out)
        elif t - self._lost_said_t >= self._p.lost_repeat_s:
            self._lost_said_t = t
            self._say(t, f"{reason}_lost", out)

    def _update_progress(self, pos: tuple[float, float]) -> int:
        """Move the progress along the route from a fix; returns the next waypoint's index.

        Progress is the projection on the nearest route segment near the current progress
        (never backwards), so a waypoint is passed once the user is nearer the next segment,
        however wide of the corner they walk; standing within ``pass_radius_m`` of it passes it
        too. Prompts come early by themselves: they are decided for the predicted position.
        """
        g, p = self._geom, self._p
        assert g is not None
        s, xt = g.locate(pos, self._s, _LOCATE_WINDOW_M + p.lookahead_m)
        s = max(self._s, s)
        k = g.index_after(s)
        if k < g.last_index and g.distance_to(pos, k) <= p.pass_radius_m:
            s = max(s, g.cum_m[k])  # standing on the waypoint: the next leg is the one to follow
            k = g.index_after(s)
        self._s, self._xtrack = s, xt
        return k

    def _track_progress(self, t: float, out: list[Out]) -> None:
        """Waypoint advance, arrival, off-route and callout crossings from the latest valid fix."""
        g, pos, p = self._geom, self._pos, self._p
        assert g is not None and pos is not None
        k = self._update_progress(pos)
        if k != self._k:
            self._k = k
            self._prev_turn_dist = None
        # arrival: only on the final leg, so a goal behind a thin wall is never "reached" early
        if self._k == g.last_index and g.distance_to(pos, self._k) <= self._arrival_radius_now():
            if self._pos_t == t:
                self._arrive_run += 1
            if self._arrive_run >= p.arrival_confirm_fixes:
                self._state = "arrived"
                self._pending = None
                self._say(t, "arrived", out, destination=self._dest)
                return
        elif self._pos_t == t:
            self._arrive_run = 0
        # off route: ask for a route from where the user actually is
        if g.distance_to_path(pos) > p.off_route_m:
            if self._off_since is None:
                self._off_since = t
            due = self._replan_t is None or t - self._replan_t >= p.replan_retry_s
            if t - self._off_since >= p.off_route_confirm_s and due:
                if self._replan_t is None:
                    self._pending = None
                    self._say(t, "off_route", out)
                out.append(ReplanRequest(t=t, x_m=pos[0], y_m=pos[1], reason="off_route"))
                self._replan_t = t
        else:
            self._off_since = None
            if self._replan_t is not None:  # walked back onto the route: carry on
                self._replan_t = None
                self._reset_steering()
            elif (
                abs(self._xtrack) > p.reroute_m
                and t - self._reroute_t >= p.replan_retry_s / 2.0
                and not self._chord_clear(pos, g.point_at(self._s + p.lookahead_m))
            ):
                # drifted beside the route where the way back to it is not clear: a new route
                # from here round the obstacle, without a word (the user is not lost)
                self._reroute_t = t
                out.append(ReplanRequest(t=t, x_m=pos[0], y_m=pos[1], reason="drift"))
        if self._replan_t is not None:
            return
        # callouts, each spoken once when its distance is crossed from above
        remaining = g.remaining_m(pos, self._k)
        if self._prev_remaining is not None:
            for d in p.callout_distances_m:  # far first, so the nearest crossed one wins
                if (
                    d > p.arrival_radius_m
                    and d not in self._goal_done
                    and self._prev_remaining > d >= remaining
                ):
                    self._goal_done.add(d)
                    self._pending = ("goal_distance", d, t)
        self._prev_remaining = remaining
        turn = g.turn_at(self._k)
        if p.turn_callout_m > 0 and abs(turn) > p.straight_deg and self._k not in self._turn_done:
            dk = g.distance_to(pos, self._k)
            if self._prev_turn_dist is not None and self._prev_turn_dist > p.turn_callout_m >= dk:
                self._turn_done.add(self._k)
                key = "turn_ahead_right" if turn > 0 else "turn_ahead_left"
                self._pending = (key, p.turn_callout_m, t)
            self._prev_turn_dist = dk

    def _flush_callout(self, t: float, out: list[Out]) -> None:
        if self._pending is None or self._state != "navigating" or self._replan_t is not None:
            return
        key, dist, since = self._pending
        if t - since > self._p.callout_max_delay_s:
            self._pending = None
        elif t - self._last_prompt_t >= self._p.min_gap_s:
            self._pending = None
            self._say(t, key, out, distance=dist)

    # -- steering ------------------------------------------------------------------------------
    def _arrival_radius_now(self) -> float:
        """The arrival radius, widened by ``arrival_lead_s`` of walking: people stop a reaction late.

        Only walking toward the goal brings them closer while they react, so the widening is
        scaled by the cosine of the heading off the goal's direction (none walking past or away).
        """
        p = self._p
        if self._standing_believed or self._halt_t is not None:
            return p.arrival_radius_m  # told to stand: they are not walking on toward the goal
        toward = 1.0
        if self._geom is not None and self._pos is not None and self._heading is not None:
            gx, gy = self._geom.goal
            if math.hypot(gx - self._pos[0], gy - self._pos[1]) > 1e-6:
                off = deviation_deg(bearing_deg(gx - self._pos[0], gy - self._pos[1]), self._heading)
                toward = max(0.0, math.cos(math.radians(off)))
        return p.arrival_radius_m + min(self._walk_speed_mps(), 1.5) * p.arrival_lead_s * toward

    def _predicted(self) -> tuple[tuple[float, float], float]:
        """Where the user will be when a prompt said now takes effect: (position, progress).

        The user walks on along the current heading for ``predict_s`` (the mean reaction time) at
        the measured speed; prompts are decided for that point, so they come one reaction early.
        """
        g, p, pos, h = self._geom, self._p, self._pos, self._heading
        assert g is not None and pos is not None and h is not None
        d = self._walk_speed_mps() * self._delay_s()
        if d < 0.05:
            return pos, self._s
        ux, uy = heading_vector(h)
        ahead = (pos[0] + ux * d, pos[1] + uy * d)
        s_pred, _ = g.locate(ahead, self._s, _LOCATE_WINDOW_M + p.lookahead_m + d)
        return ahead, max(self._s, s_pred)

    def _desired_bearing(self, pos: tuple[float, float], s_m: float) -> float:
        """Where the user at ``pos`` should head: pure pursuit of the route point ``lookahead_m`` on.

        The chord from the user to a point of the route a little ahead both follows the route
        round a corner and pulls a drifting user back onto it (by ``atan(drift / lookahead)``),
        and since the route keeps clear of obstacles, so does a short chord to it. Near the goal
        the goal itself is the target.
        """
        g, p = self._geom, self._p
        assert g is not None
        tx, ty = g.point_at(s_m + p.lookahead_m)
        if math.hypot(tx - pos[0], ty - pos[1]) < 1e-6:
            tx, ty = g.goal
        if math.hypot(tx - pos[0], ty - pos[1]) < 1e-6:
            return self._heading if self._heading is not None else 0.0
        return bearing_deg(tx - pos[0], ty - pos[1])

    def _delay_s(self) -> float:
        """The user's reaction delay: learnt from their turns, ``predict_s`` until then."""
        return self.reaction.delay_s if self._p.reaction_samples > 0 else self._p.predict_s

    def _walk_speed_mps(self) -> float:
        """Speed over the last second of valid fixes (one-second baseline: fix noise averages out)."""
        hist = self._hist
        if len(hist) < 2:
            return 0.0
        (t0, x0, y0), (t1, x1, y1) = hist[0], hist[-1]
        if t1 - t0 < 0.3:
            return 0.0
        return min(2.5, math.hypot(x1 - x0, y1 - y0) / (t1 - t0))

    def _anticipate(self, dev: float) -> float:
        """Deviation the user will have once they react, if they are turning toward the target."""
        toward_dps = self._rate_dps * math.copysign(1.0, dev)
        if dev == 0.0 or toward_dps <= self._p.turning_rate_dps:
            return dev
        p = self._p
        lead_s = max(0.0, p.anticipation_s + self._delay_s() - p.predict_s)
        lead = min(toward_dps * lead_s, p.max_anticipation_deg)
        return math.copysign(max(0.0, abs(dev) - lead), dev)

    def _halt(self, t: float, out: list[Out], *, replan: bool, spot: SpotTurn | None = None) -> None:
        """Say "stop" and wait for the user to stand; ``replan``: then ask for a route from there.

        ``spot``: the turn on the spot this "stop" ends (looked at again once the user stands).
        """
        self._reset_steering()
        self._halt_t, self._halt_replan = t, replan
        self._halt_spot = spot
        self._halt_xy = self._pos
        self._last_direction_t = t
        self._standing_believed = True
        if spot is None:
            # the user carries out the turn on the spot before this "stop": its onset still
            # measures their delay
            self.reaction.prompted(t, 0, self._heading, turning=False)
        self._say(t, "stop", out)

    def _sharp_corner_ahead(self) -> bool:
        """A corner sharper than ``sharp_turn_deg`` is one reaction time of walking ahead.

        Walking people turn 0.5–1.5 s late, i.e. up to a metre off at a right angle; stopped
        first, they turn where they stand and set off along a route planned from there.
        """
        g, p, pos = self._geom, self._p, self._pos
        if p.sharp_turn_deg <= 0 or g is None or pos is None or self._k >= g.last_index:
            return False
        if abs(g.turn_at(self._k)) <= p.sharp_turn_deg:
            return False
        v = self._walk_speed_mps()
        if v < _WALKING_MPS:
            return False
        if self._halt_xy is not None and math.dist(pos, self._halt_xy) < _CORNER_STOP_AGAIN_M:
            return False  # just set off from a stop: this corner is the one turned at
        return g.distance_to(pos, self._k) <= v * self._delay_s() + p.corner_stop_m

    def _safe_bearing(self, pos: tuple[float, float], desired: float) -> float:
        """The heading nearest ``desired`` that stays clear even if carried out ``cone_deg`` off.

        People carry a direction out to within ~15° (a nudge is 10–30°, a turn stopped by a
        cue 0.5–1.5 s late). The bearing asked for must be safe for the next ``cone_s`` of walking
        across that whole cone, so near a wall or a table corner the request leans away from it;
        in the open it is the pursuit bearing itself.
        """
        if self._clearance is None:
            return desired
        p = self._p
        x, y = pos
        need = min(p.body_radius_m + p.safety_buffer_m, self._clearance(x, y) - 0.02)
        dist = max(self._walk_speed_mps(), self.reaction.speed_mps) * p.cone_s
        cone = p.cone_deg

        def safe(b: float) -> bool:
            return self._clear_run_m((x, y), b, need, dist, spread_deg=cone) >= dist

        if safe(desired):
            return desired
        step = 5.0
        k = 1
        while k * step <= p.max_lean_deg:
            for b in (desired - k * step, desired + k * step):
                if safe(b):
                    return wrap360(b)
            k += 1
        return desired

    def _touch_in_s(self, horizon_s: float) -> float:
        """Seconds until the body would come within ``safety_buffer_m`` of an obstacle, walking on.

        Straight on along the current heading at the measured speed, on the map's clearance.
        Room the fix already shows as short (a fix next to a wall) only counts when the walk
        ahead goes deeper into it. ``inf`` when nothing is in the way (or no clearance is known).
        """
        if self._clearance is None or self._pos is None or self._heading is None:
            return math.inf
        v = self._walk_speed_mps()
        if v < _WALKING_MPS:
            return math.inf  # standing or turning on the spot (fix noise reads as ~0.1–0.2 m/s)
        # the measured speed lags the feet by its baseline (a user setting off reads half their
        # pace for half a second): the user's own cruising pace is the one to stop in time for
        v = max(v, self._pace_mps())
        p = self._p
        x0, y0 = self._pos
        now = self._clearance(x0, y0)
        thr = min(p.body_radius_m + p.safety_buffer_m, now - 0.05)
        dist = v * horizon_s
        run = self._clear_run_m((x0, y0), self._heading, thr, dist, spread_deg=0.0)
        return math.inf if run >= dist else (run + _RAY_STEP_M) / v

    def _chord_clear(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """True if the body can walk straight from ``a`` to ``b`` keeping ``safety_buffer_m``."""
        if self._clearance is None:
            return True
        p = self._p
        need = min(p.body_radius_m + p.safety_buffer_m, self._clearance(*a) - 0.05)
        n = max(1, math.ceil(math.dist(a, b) / 0.05))
        for i in range(1, n + 1):
            f = i / n
            if self._clearance(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])) < need:
                return False
        return True

    def _in_flight(self, t: float) -> str | None:
        """A slight/turn/rotate prompt the user has not carried out yet (or is carrying out)."""
        c = self._flight
        if c is None:
            return None
        p = self._p
        settled = self._turned_since_prompt and self._still_since is not None
        if t - self._flight_t > p.prompt_effect_s or (settled and t - self._still_since >= p.settle_s):
            self._flight = None
            if c in (SLIGHT_LEFT, SLIGHT_RIGHT) and self._announced == c and self._turned_since_prompt:
                # "slight" is a one-off nudge: once done the user walks straight on by themselves.
                # Not carried out at all, it stands and is repeated at the repeat interval.
                self._announced = GO_STRAIGHT
            return None
        return c

    def _evaluate(self, t: float, out: list[Out], force: bool = False) -> None:
        """Decide whether a direction prompt is due now."""
        g, p = self._geom, self._p
        if self._state != "navigating" or g is None or self._replan_t is not None:
            return
        if not (self._pos_fresh(t) and self._heading_fresh(t)):
            return
        assert self._pos is not None and self._heading is not None
        if self._k == g.last_index and g.distance_to(self._pos, self._k) <= p.arrival_radius_m * _QUIET_SHARE:
            # the bearing to a point this close is noise: wait for arrival to confirm. Only
            # well inside the radius: at its rim one noisy fix inside would silence the cue that
            # ends a turn, and the user turns on and walks off
            return
        if self._spot is not None:
            self._spot_step(t, out)
            return
        if self._hop_stop_t is not None:
            if t >= self._hop_stop_t:
                self._hop_stop_t = None
                self._halt(t, out, replan=False)
            return
        if self._halt_t is not None:
            # "stop" was said: once the user stands still (or had time to), give the way on
            settled = (
                t - self._halt_t >= self._delay_s() + _STOP_JITTER_S
                and self._walk_speed_mps() < _STANDING_MPS
                and self._still_since is not None
                and t - self._still_since >= p.settle_s
            )
            if not settled and t - self._halt_t < p.prompt_effect_s:
                return
            replan, self._halt_t = self._halt_replan, None
            sp, self._halt_spot = self._halt_spot, None
            if sp is not None and sp.turned_deg(self._heading) < _NOT_TURNED_DEG:
                # "stop" came before the turn could be seen and no turn came: not heard; the
                # same prompt again at the repeat interval, not a rotate/stop chatter
                self._announced = sp.command
                self._last_direction_t = sp.t_said
                return
            self._announced = None
            force = True
            if replan and self._pos is not None:
                # a fresh route from where the user stands, round whatever they nearly touched
                out.append(ReplanRequest(t=t, x_m=self._pos[0], y_m=self._pos[1], reason="stopped"))
                return
        touch = self._touch_in_s(max(p.avoid_ahead_s, p.stop_ahead_s))
        if not force and (touch <= p.stop_ahead_s or self._sharp_corner_ahead()):
            self._halt(t, out, replan=True)
            return
        if self._is_standing(t):
            self._standing_prompt(t, out, force)
            return
        if self._setoff_t is not None:
            if self._walk_speed_mps() < _WALKING_MPS and t - self._setoff_t < p.prompt_effect_s:
                # "go straight" was said to a standing user who has not set off yet: a turn
                # prompt now is carried out after the go, at once and by a guessed amount
                return
            self._setoff_t = None
        urgent = touch <= p.avoid_ahead_s
        ppos, s_pred = self._predicted()
        desired = self._safe_bearing(ppos, self._desired_bearing(ppos, s_pred))
        dev = deviation_deg(desired, self._heading)
        self._dev = dev
        eff = self._anticipate(dev)
        flight = self._in_flight(t)
        if flight in (SLIGHT_LEFT, SLIGHT_RIGHT) and eff * direction_of(flight) > 0:
            # the nudge already said will take ~20° of this: do not ask for it twice
            eff = math.copysign(max(0.0, abs(eff) - _SLIGHT_EXPECTED_DEG), eff)
        cmd = classify(eff, self._cmd, p)
        if urgent and cmd == GO_STRAIGHT and abs(eff) > p.hysteresis_deg:
            cmd = SLIGHT_RIGHT if eff > 0 else SLIGHT_LEFT  # on course for an obstacle: nudge now
        if cmd != self._cmd:
            self._cmd, self._cmd_since = cmd, t
        # callouts and notices do not hold a direction prompt back: the speech queue puts TURN first
        since_prompt = t - self._last_direction_t
        turning = abs(self._rate_dps) > p.turning_rate_dps
        if force or self._announced is None:
            self._announce(t, cmd, out)
        elif cmd != self._announced:
            if cmd == GO_STRAIGHT:
                # the stop cue for a turn is never held back: latency here means overshoot. A
                # nudge ends by itself, so there is nothing to stop after "slight".
                if self._announced not in (SLIGHT_LEFT, SLIGHT_RIGHT):
                    self._announce(t, cmd, out)
            elif flight is not None:
                # one prompt at a time: people carry prompts out in the order heard, so a second
                # one said before the first is done only lands late. Only a stronger request the
                # same way gets through, when an obstacle is close ahead.
                if urgent and direction_of(flight) == direction_of(cmd) and _stronger(cmd, flight):
                    self._announce(t, cmd, out)
            elif turning and since_prompt < p.repeat_interval_s:
                return  # the user is turning: let it settle instead of piling prompts up
            elif urgent or (
                t - self._cmd_since >= p.dwell_s
                and (since_prompt >= p.min_gap_s or _stronger(cmd, self._announced))
            ):
                self._announce(t, cmd, out)
        else:
            interval = p.reassure_interval_s if cmd == GO_STRAIGHT else p.repeat_interval_s
            toward = self._rate_dps * direction_of(cmd) > p.turning_rate_dps
            # turned, then stopped short of the target: say it again once the turn has settled
            stopped_short = (
                cmd != GO_STRAIGHT
                and flight is None
                and self._turned_since_prompt
                and self._still_since is not None
                and t - self._still_since >= p.settle_s
            )
            due = t - self._announced_t >= interval or stopped_short
            if due and not toward and since_prompt >= p.min_gap_s:
                self._announce(t, cmd, out)

    def _is_standing(self, t: float) -> bool:
        """The user stands: told so last ("stop", "rotate", a new trip), or measured still.

        Measured only once the last direction prompt had time to take effect: right after "go
        straight" a standing user is still standing for a reaction delay.
        """
        if self._standing_believed:
            return True
        return (
            self._walk_speed_mps() < _STANDING_MPS and t - self._last_direction_t >= self._p.prompt_effect_s
        )

    def _standing_prompt(self, t: float, out: list[Out], force: bool) -> None:
        """Send a standing user off along a clear heading, or turn them on the spot toward one.

        A standing user is never given "slight"/"turn": they would turn by a guessed amount and
        walk off at once. "Go straight" goes only when the heading is near the route's and the
        walk along it stays clear until the next prompt could land; otherwise "rotate" with a
        timed "stop" (:mod:`uwbnav.guidance.spot_turn`) turns them where they stand.
        """
        p = self._p
        assert self._pos is not None and self._heading is not None
        pos = self._stand_xy()
        # after a few turns on the spot that found no clear way, settle for less buffer, down to
        # the body itself (the planner's own margin): standing for ever is no guidance either
        need = self._go_need_m(pos)
        relax = min(self._spot_tries // _SPOT_TRIES_RELAX, 2)
        if relax:
            need = min(need, p.body_radius_m + (p.safety_buffer_m / 2.0 if relax == 1 else _GO_LAST_BUFFER_M))
        route_way = self._safe_bearing(pos, self._desired_bearing(pos, self._s))
        full = self._go_dist_m()
        hop_need = _HOP_MIN_M + self._hop_slack_m()
        kept = self._go_target
        if (
            kept is not None
            and abs(deviation_deg(kept[0], route_way)) <= _GO_SEARCH_STEPS * 5.0
            and self._clear_run_m(pos, kept[0], need, kept[1]) >= kept[1]
        ):
            # the way the user is being turned to is still clear: keep it. Re-searching from
            # each new fix flips between two clear ways either side of the route's and turns the
            # user back and forth
            desired, length = kept
        else:
            # a way clear for the whole walk-off; in a tight spot, one clear for a short hop
            found = self._go_bearing(pos, route_way, need, full)
            length = full
            if found is None:
                found, length = self._go_bearing(pos, route_way, need, hop_need), hop_need
            desired = found if found is not None else route_way
        dev = deviation_deg(desired, self._heading)
        self._dev = dev
        # on a clear bearing's fan already (a turn on the spot lands within ~±10°, the fan may be
        # narrower): its own ray is then one of those checked
        run, reach = 0.0, max(full, length)
        if abs(dev) <= _GO_SPREAD_DEG:
            run = self._clear_run_m(pos, self._heading, need, reach, spread_deg=0.0)
        if run < length and abs(dev) <= p.standing_go_deg:
            run = self._clear_run_m(pos, self._heading, need, reach)
        go = run >= length
        sign = 1 if dev > 0 else -1
        cmd = GO_STRAIGHT if go else (ROTATE_RIGHT if sign > 0 else ROTATE_LEFT)
        if cmd != self._cmd or abs(self._rate_dps) > p.turning_rate_dps:
            # while the heading moves the user may be turning by themselves: nothing has settled
            self._cmd, self._cmd_since = cmd, t
        interval = p.reassure_interval_s if cmd == GO_STRAIGHT else p.repeat_interval_s
        due = (
            force
            or self._announced is None
            or (cmd != self._announced and t - self._cmd_since >= p.dwell_s)
            or t - self._last_direction_t >= interval
        )
        if not due:
            return
        if go:
            self._spot_tries = 0
            self._go_target = None
            self._announce(t, GO_STRAIGHT, out)
            self._setoff_t = t
            if run < full:
                # a hop: "stop" said the hop's walking time after "go", so both land a reaction
                # late and the user stops short of what the walk runs into
                self._hop_stop_t = t + (run - self._hop_slack_m()) / self._pace_mps()
            return
        self._spot_tries += 1
        self._go_target = (desired, length)
        self._spot = SpotTurn(t_said=t, sign=sign, target_deg=desired, start_deg=self._heading)
        self._announce(t, self._spot.command, out)

    def _stand_xy(self) -> tuple[float, float]:
        """Where the user stands: the mean of the fixes since they stopped (see ``StandPoint``)."""
        assert self._pos is not None
        mean = self._stand.xy
        return mean if mean is not None and self._stand.count >= _STAND_MIN_FIXES else self._pos

    def _spot_step(self, t: float, out: list[Out]) -> None:
        """A turn on the spot is under way: say "stop" one reaction delay before it is done."""
        sp = self._spot
        assert sp is not None and self._heading is not None
        verdict = sp.step(t, self._heading, self._rate_dps, self._delay_s(), self.reaction.rotate_dps)
        if verdict == "wait":
            return
        if verdict == "unheard":
            self._spot = None  # still standing; the prompt is repeated at the repeat interval
            return
        if sp.seen and sp.turned_deg(self._heading) >= _LEARN_ROTATION_DEG:
            self.reaction.on_rotation(sp.peak_dps)
        self._halt(t, out, replan=False, spot=sp)

    def _go_dist_m(self) -> float:
        """The walk off a standing user must have clear: until a correction can land.

        That is one reaction delay plus the time to see the walk, at the user's pace.
        """
        return max(_GO_MIN_M, self._pace_mps() * (self._delay_s() + _SEE_WALK_S))

    def _hop_slack_m(self) -> float:
        """How far a timed hop may overrun: the spread of two reaction delays, at the user's pace."""
        return self._pace_mps() * 2.0 * _HOP_JITTER_S + _RAY_STEP_M

    def _clear_run_m(
        self,
        pos: tuple[float, float],
        bearing: float,
        need_m: float,
        max_m: float,
        spread_deg: float = _GO_SPREAD_DEG,
    ) -> float:
        """How far walking straight along ``bearing`` from ``pos`` keeps ``need_m`` of room.

        Checked up to ``max_m``, across the heading's own uncertainty (``spread_deg`` either side:
        IMU error and the first steps' sway).
        """
        if self._clearance is None:
            return max_m
        x, y = pos
        run = max_m
        for a in (0.0, -spread_deg, spread_deg) if spread_deg > 0.0 else (0.0,):
            ux, uy = heading_vector(bearing + a)
            d = _RAY_STEP_M
            while d <= run + 1e-9:
                if self._clearance(x + ux * d, y + uy * d) < need_m:
                    run = d - _RAY_STEP_M
                    break
                d += _RAY_STEP_M
        return max(0.0, run)

    def _pace_mps(self) -> float:
        """The speed to keep safe at: the user's learnt cruising pace, or a brisk indoor walk.

        Before the first second of walking nothing is known of them; a slow prior would send
        a fast walker off along a walk that is only clear for a slow one.
        """
        r = self.reaction
        return r.speed_mps if r.speed_learnt else max(r.speed_mps, _BRISK_MPS)

    def _go_need_m(self, pos: tuple[float, float]) -> float:
        """Room the walk off must keep: body + buffer, or what the spot itself has, if less."""
        p = self._p
        full = p.body_radius_m + p.safety_buffer_m
        if self._clearance is None:
            return full
        return min(full, self._clearance(*pos) - 0.02)

    def _go_bearing(
        self, pos: tuple[float, float], desired: float, need_m: float, length_m: float
    ) -> float | None:
        """The bearing nearest ``desired`` with ``length_m`` of clear walk (see ``_clear_run_m``).

        ``None`` when there is none within 90° of it.
        """
        if self._clearance is None:
            return desired
        for k in range(_GO_SEARCH_STEPS + 1):
            for b in (desired,) if k == 0 else (desired - k * 5.0, desired + k * 5.0):
                if self._clear_run_m(pos, b, need_m, length_m) >= length_m:
                    return wrap360(b)
        return None

    def _announce(self, t: float, cmd: str, out: list[Out]) -> None:
        self._announced, self._announced_t = cmd, t
        self._last_direction_t = t
        self._turned_since_prompt = False
        self._flight, self._flight_t = (None, t) if cmd == GO_STRAIGHT else (cmd, t)
        # "stop" and "rotate" leave the user standing; anything else sets them walking
        self._standing_believed = cmd in (ROTATE_LEFT, ROTATE_RIGHT)
        turning = abs(self._rate_dps) > self._p.turning_rate_dps
        self.reaction.prompted(t, direction_of(cmd), self._heading, turning=turning)
        self._say(t, cmd, out)


_STRENGTH = {
    GO_STRAIGHT: 0,
    SLIGHT_LEFT: 1,
    SLIGHT_RIGHT: 1,
    TURN_LEFT: 2,
    TURN_RIGHT: 2,
    ROTATE_LEFT: 3,
    ROTATE_RIGHT: 3,
}


def _stronger(cmd: str, than: str | None) -> bool:
    """``cmd`` asks for more turning than ``than`` in the same direction (an escalation)."""
    if than is None or direction_of(cmd) != direction_of(than):
        return than == GO_STRAIGHT and _STRENGTH.get(cmd, 0) >= 2
    return _STRENGTH.get(cmd, 0) > _STRENGTH.get(than, 0)
