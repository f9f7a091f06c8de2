"""Turn-by-turn voice guidance: fixes, map headings and a route in, prompts and replan requests out.

Clock-free: every input carries its own time ``t`` and :meth:`Guide.tick` lets time pass, so the
live daemon, replay and the simulator run the same logic. The rules, in order of importance:

1. **Right first.** No prompt is derived from an invalid or stale fix or a stale heading; when
   either goes missing the user hears "Stop. Position lost." (or "Direction lost") and nothing
   else until the input is back and confirmed. "Arrived" needs several consecutive fixes inside
   the arrival radius on the final leg.
2. **Calm second.** A direction prompt is spoken when the command category changes (with
   hysteresis, see :func:`~uwbnav.guidance.deviation.classify`) and a new category must hold for
   ``dwell_s``; a standing command is repeated no more often than its interval. While the user is
   turning, nothing new is said except the stop cue "go straight", which fires early by the
   predicted reaction-time overshoot (NavCog users over-rotate ~17°, HARDWARE.md §7).
3. **Ahead of the user.** Steering aims at the next waypoint and moves on inside the pass radius
   or once the user is past the waypoint; callouts announce the goal and each turn in advance.
"""

from __future__ import annotations

import math
from typing import Any

from uwbnav.frames import bearing_deg, deviation_deg, wrap180, wrap360
from uwbnav.guidance.actions import ReplanRequest
from uwbnav.guidance.catalog import Catalog
from uwbnav.guidance.deviation import COMMANDS, GO_STRAIGHT, classify, direction_of
from uwbnav.guidance.params import GuidanceParams
from uwbnav.guidance.route_geometry import RouteGeometry
from uwbnav.records import Fix, Priority, Route, Say

Out = Say | ReplanRequest

# Says whose command is not listed here are INFO.
PRIORITIES: dict[str, Priority] = {
    "position_lost": Priority.SAFETY,
    "heading_lost": Priority.SAFETY,
    "arrived": Priority.ARRIVAL,
    **{c: Priority.TURN for c in COMMANDS},
}

GUIDE_KEYS: tuple[str, ...] = (
    *COMMANDS,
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
        self._arrive_run = 0
        self._goal_done: set[float] = set()
        self._turn_done: set[int] = set()
        self._prev_remaining: float | None = None
        self._prev_turn_dist: float | None = None
        self._pending: tuple[str, float, float] | None = None  # (key, distance, since)
        self._off_since: float | None = None
        self._replan_t: float | None = None
        self._lost_reason: str | None = None
        self._lost_said_t = _NEG_INF
        self._last_prompt_t = _NEG_INF
        self._last_direction_t = _NEG_INF
        self._dev: float | None = None
        self._reset_steering()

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
        self._k = geom.advance(self._pos, 1, self._p.pass_radius_m) if self._pos else min(1, geom.last_index)
        self._reset_steering()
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
        self._evaluate(t, out, force=True)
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
        self._target_changed = False
        self._turned_since_prompt = False
        self._still_since: float | None = None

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

    def _track_progress(self, t: float, out: list[Out]) -> None:
        """Waypoint advance, arrival, off-route and callout crossings from the latest valid fix."""
        g, pos, p = self._geom, self._pos, self._p
        assert g is not None and pos is not None
        # announce a corner one reaction time early, so the turn starts at the corner, not past it
        radius = max(p.pass_radius_m, min(self._speed_mps * p.corner_lead_s, 2.0 * p.pass_radius_m))
        k = g.advance(pos, self._k, radius)
        if k != self._k:
            self._k = k
            self._target_changed = True
            self._prev_turn_dist = None
        # arrival: only on the final leg, so a goal behind a thin wall is never "reached" early
        if self._k == g.last_index and g.distance_to(pos, self._k) <= p.arrival_radius_m:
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

    def _anticipate(self, dev: float) -> float:
        """Deviation the user will have once they react, if they are turning toward the target."""
        toward_dps = self._rate_dps * math.copysign(1.0, dev)
        if dev == 0.0 or toward_dps <= self._p.turning_rate_dps:
            return dev
        lead = min(toward_dps * self._p.anticipation_s, self._p.max_anticipation_deg)
        return math.copysign(max(0.0, abs(dev) - lead), dev)

    def _evaluate(self, t: float, out: list[Out], force: bool = False) -> None:
        """Decide whether a direction prompt is due now."""
        g, p = self._geom, self._p
        if self._state != "navigating" or g is None or self._replan_t is not None:
            return
        if not (self._pos_fresh(t) and self._heading_fresh(t)):
            return
        assert self._pos is not None and self._heading is not None
        if self._k == g.last_index and g.distance_to(self._pos, self._k) <= p.arrival_radius_m:
            return  # the bearing to a point this close is noise: wait for arrival to confirm
        dev = deviation_deg(g.bearing_to(self._pos, self._k), self._heading)
        self._dev = dev
        cmd = classify(self._anticipate(dev), self._cmd, p)
        if cmd != self._cmd:
            self._cmd, self._cmd_since = cmd, t
        urgent, self._target_changed = self._target_changed, False
        # callouts and notices do not hold a direction prompt back: the speech queue puts TURN first
        since_prompt = t - self._last_direction_t
        if force or self._announced is None:
            self._announce(t, cmd, out)
        elif urgent and cmd != GO_STRAIGHT and (cmd != self._announced or since_prompt >= p.min_gap_s):
            self._announce(t, cmd, out)  # a new leg: the last prompt was about another target
        elif cmd != self._announced:
            if cmd == GO_STRAIGHT:
                # the stop cue and a new leg are never held back: latency here means overshoot
                self._announce(t, cmd, out)
            elif abs(self._rate_dps) > p.turning_rate_dps and since_prompt < p.repeat_interval_s:
                return  # the user is turning: let it settle instead of piling prompts up
            elif t - self._cmd_since >= p.dwell_s and since_prompt >= p.min_gap_s:
                self._announce(t, cmd, out)
        else:
            interval = p.reassure_interval_s if cmd == GO_STRAIGHT else p.repeat_interval_s
            toward = self._rate_dps * direction_of(cmd) > p.turning_rate_dps
            # turned, then stopped short of the target: say it again once the turn has settled
            stopped_short = (
                cmd != GO_STRAIGHT
                and self._turned_since_prompt
                and self._still_since is not None
                and t - self._still_since >= p.settle_s
            )
            due = t - self._announced_t >= interval or stopped_short
            if due and not toward and since_prompt >= p.min_gap_s:
                self._announce(t, cmd, out)

    def _announce(self, t: float, cmd: str, out: list[Out]) -> None:
        self._announced, self._announced_t = cmd, t
        self._last_direction_t = t
        self._turned_since_prompt = False
        self._say(t, cmd, out)
