"""The navigation core: records in, records out, no clock, no I/O.

The asyncio daemon (``uwbnav run``), ``uwbnav replay`` and the simulator (``demo``,
``simulate``) all drive this one class, so what is tested in simulation and replay is exactly
what runs on the helmet.

Time comes only from the records and from :meth:`Navigator.tick`. Periodic work (staleness,
repeat intervals) runs on a fixed grid of instants ``k * tick_s`` that are processed in time
order, interleaved with the records: an instant is processed before the first record that is
later than it. The outputs therefore depend only on the sequence of input records and their
times, never on when the daemon happened to call ``tick`` -- which is what makes a session log
replay to the same spoken instructions. The caller must feed records with non-decreasing ``t``
(the daemon clamps; logs are written in feed order).
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from uwbnav.frames import wrap360
from uwbnav.guidance import CancelNavigation, RepeatLast, ReplanRequest, StartNavigation, WhereAmI
from uwbnav.records import ButtonEvent, Fix, Heading, Priority, Range, Record, Route, Say, Status

log = logging.getLogger(__name__)

#: Period of the navigator's internal clock grid. 10 Hz is fast enough for staleness and
#: repeat timers (the shortest is ~1 s) and cheap on a Pi.
TICK_S = 0.1

#: A jump in time processes at most this many grid instants (60 s at 10 Hz): enough for every
#: staleness and repeat timer to fire as it would have, and bounded work for a log line with
#: t = 1e9. The instants past it are skipped (one warning); the last one before ``t`` still runs.
MAX_CATCHUP_INSTANTS = 600

#: No range from an anchor for this long: the anchor is reported missing (once).
ANCHOR_MISSING_S = 3.0
#: No heading record for this long: the IMU is reported lost.
HEADING_STALE_S = 2.0
#: States in which what the guide says reaches the speaker: a trip, and the watch after its
#: arrival (someone who walks on toward something still hears the alert).
_GUIDED = ("navigating", "arrived")


def _mirrored(method: Any) -> Any:
    """A public entry point: the Says it returns go into the speech mirror (once, at the top)."""

    @functools.wraps(method)
    def wrapper(self: Navigator, *args: Any, **kwargs: Any) -> list[Record]:
        self._depth += 1
        try:
            out = method(self, *args, **kwargs)
        finally:
            self._depth -= 1
        if self._depth == 0 and self.speech is not None:
            self.speech.advance(self._t)
            for r in out:
                if isinstance(r, Say):
                    self.speech.push(r)
        return out

    return wrapper


@dataclass(frozen=True, slots=True)
class _PendingStart:
    destination: str
    t: float


class Navigator:
    """Positioning, planning, guidance and destination selection wired together.

    Parameters
    ----------
    navmap:
        The :class:`uwbnav.planning.NavMap` being navigated (destinations live there).
    positioner:
        A :class:`uwbnav.positioning.Positioner` for the map's anchors.
    planner:
        A :class:`uwbnav.planning.RoutePlanner` on ``navmap``.
    guide:
        A :class:`uwbnav.guidance.Guide`.
    selector:
        A :class:`uwbnav.guidance.Selector` over ``navmap.destinations``.
    catalog:
        The :class:`uwbnav.guidance.Catalog` the guide and selector use.
    lang:
        Language code for everything said.
    heading_offset_deg:
        Added to the raw IMU yaw to give the map bearing (docs/formats.md).
    """

    def __init__(
        self,
        navmap: Any,
        positioner: Any,
        planner: Any,
        guide: Any,
        selector: Any,
        *,
        catalog: Any,
        lang: str = "en",
        heading_offset_deg: float = 0.0,
        tick_s: float = TICK_S,
        speech: Any = None,
    ) -> None:
        self.navmap = navmap
        self.positioner = positioner
        self.planner = planner
        self.guide = guide
        self.selector = selector
        self.catalog = catalog
        self.lang = lang
        self.heading_offset_deg = float(heading_offset_deg)
        self.tick_s = float(tick_s)

        self.state = "idle"
        self.destination: Any = None
        self.route: Route | None = None
        self.last_fix: Fix | None = None
        self.last_valid_fix: Fix | None = None
        self.last_heading: Heading | None = None
        self.bearing_deg: float | None = None
        self.last_say: Say | None = None
        self._pending: _PendingStart | None = None
        self._t = -math.inf  # latest time seen
        self._next_instant: int | None = None  # index k of the next grid instant to process
        self._last_range_t: dict[str, float] = {}
        self._missing_anchors: set[str] = set()
        self._imu_lost = False
        self._imu_calib: tuple[int, int, int, int] | None = None
        self.counters: dict[str, int] = {}
        # What the speaker is doing, on the records' clock (a SpeechChannel): every Say that
        # leaves the navigator goes into it, so guidance knows when each prompt will be heard.
        self.speech = speech
        self._depth = 0
        set_speech = getattr(guide, "set_speech", None)
        if speech is not None and callable(set_speech):
            set_speech(speech)
        # Guidance looks ahead along the user's heading on the planner's clearance of the current
        # map (a bound method: it follows map reloads by itself).
        set_clearance = getattr(guide, "set_clearance", None)
        clearance_at = getattr(planner, "clearance_at", None)
        if callable(set_clearance) and callable(clearance_at):
            set_clearance(clearance_at)

    # ------------------------------------------------------------------ time

    @property
    def t(self) -> float:
        """The latest time the navigator has seen (seconds; ``-inf`` before the first record)."""
        return self._t

    def _advance(self, t: float, *, inclusive: bool) -> list[Record]:
        """Process the grid instants up to ``t`` (strictly before it unless ``inclusive``)."""
        out: list[Record] = []
        if not math.isfinite(t):
            return out
        if self._next_instant is None:
            self._next_instant = math.floor(t / self.tick_s) + 1
            return out
        done = 0
        while True:
            ti = self._next_instant * self.tick_s
            if ti > t or (ti == t and not inclusive):
                break
            if done == MAX_CATCHUP_INSTANTS:
                skip = math.floor(t / self.tick_s) - 1 - self._next_instant  # keep the last one or two
                if skip > 0:
                    log.warning("time jumps to t=%g: %d timer instants skipped", t, skip)
                    self.counters["instants_skipped"] = self.counters.get("instants_skipped", 0) + skip
                    self._next_instant += skip
                    continue
            elif done > MAX_CATCHUP_INSTANTS + 2:  # far past 1e15 s, k * tick_s rounds to t itself
                self._next_instant = math.floor(t / self.tick_s) + 1
                break
            self._next_instant += 1
            done += 1
            out.extend(self._on_instant(ti))
        return out

    @_mirrored
    def tick(self, t: float) -> list[Record]:
        """Let time pass up to ``t`` without a record (the daemon calls this at ~10 Hz)."""
        out = self._advance(t, inclusive=True)
        self._t = max(self._t, t)
        return out

    # ------------------------------------------------------------------ records

    @_mirrored
    def feed(self, rec: Record) -> list[Record]:
        """Process one record; returns the records it produced (fixes, routes, says, statuses).

        Records of output types (``Fix``, ``Route``, ``Say``, ``Status``) read back from a session
        log only move time forward, so a recorded session replays on the same clock grid.
        """
        out = self._advance(rec.t, inclusive=False)
        self._t = max(self._t, rec.t)
        if isinstance(rec, Range):
            out.extend(self._on_range(rec))
        elif isinstance(rec, Heading):
            out.extend(self._on_heading(rec))
        elif isinstance(rec, ButtonEvent):
            out.extend(self._on_button(rec))
        return self._note(out)

    def _note(self, out: list[Record]) -> list[Record]:
        for r in out:
            if isinstance(r, Say):
                self.last_say = r
        return out

    def _on_range(self, rng: Range) -> list[Record]:
        out: list[Record] = []
        if rng.is_plausible:
            self._last_range_t[rng.anchor] = rng.t
            if rng.anchor in self._missing_anchors:
                self._missing_anchors.discard(rng.anchor)
                out.append(Status(rng.t, f"anchor:{rng.anchor}", "ok", "ranges again"))
        fix = self.positioner.update(rng)
        if fix is not None:
            out.extend(self._on_fix(fix))
        return out

    def _on_fix(self, fix: Fix) -> list[Record]:
        """A fix, from a range or from coasting through a gap: to the guide and the log."""
        out: list[Record] = [fix]
        self.last_fix = fix
        if fix.valid:
            self.last_valid_fix = fix
        # The guide hears every fix and heading, navigating or not, so that a trip starts with
        # a known position and direction instead of an instant "position lost".
        guide_out = self.guide.on_fix(fix)
        if self._pending is not None and fix.valid:
            pending, self._pending = self._pending, None
            out.extend(self._start_trip(fix.t, pending.destination))
        elif self.state in _GUIDED:
            out.extend(self._handle_guide(guide_out, fix.t))
        return out

    def _on_heading(self, h: Heading) -> list[Record]:
        out: list[Record] = []
        self.last_heading = h
        self.bearing_deg = wrap360(h.yaw_deg + self.heading_offset_deg)
        # The particle filter walks its particles along the heading, and its stand/walk
        # detector reads the linear acceleration (docs/positioning.md).
        set_heading = getattr(self.positioner, "set_heading", None)
        if set_heading is not None:
            if h.lin_acc_mps2 is None:
                set_heading(h.t, self.bearing_deg)
            else:
                set_heading(h.t, self.bearing_deg, h.lin_acc_mps2)
            # no range for a moment (a body shadowing every anchor): the cloud walks on by the
            # IMU and its fixes carry the trip through the gap (docs/positioning.md, "Coasting")
            coast = getattr(self.positioner, "coast", None)
            fix = coast(h.t) if coast is not None else None
            if fix is not None:
                out.extend(self._on_fix(fix))
        if self._imu_lost:
            self._imu_lost = False
            out.append(Status(h.t, "imu", "ok", "heading again"))
        if h.calib is not None and h.calib != self._imu_calib:
            self._imu_calib = h.calib
            out.append(
                Status(h.t, "imu_calib", "ok" if min(h.calib) >= 2 else "degraded", str(list(h.calib)))
            )
        # what the IMU says of the feet keeps a standing wearer's fix scatter from raising alerts
        guide_out = self.guide.on_heading(h.t, self.bearing_deg, feet=self._gait_state(h.t))
        if self.state in _GUIDED:
            out.extend(self._handle_guide(guide_out, h.t))
        return out

    def _on_button(self, ev: ButtonEvent) -> list[Record]:
        actions = self.selector.on_button(ev, navigating=self.state == "navigating")
        return self._handle_actions(actions, ev.t)

    def _on_instant(self, t: float) -> list[Record]:
        out: list[Record] = []
        for anchor, last in self._last_range_t.items():
            if anchor not in self._missing_anchors and t - last > ANCHOR_MISSING_S:
                self._missing_anchors.add(anchor)
                # The caregiver's business first: a status (page and journal), not the wearer's.
                # The position may well stay valid on the other anchors; if guidance is affected,
                # the guide itself says "Stop. Position lost." (once, with repeats far apart).
                out.append(Status(t, f"anchor:{anchor}", "lost", f"no range for {t - last:.1f} s"))
        if self.last_heading is not None and not self._imu_lost and t - self.last_heading.t > HEADING_STALE_S:
            self._imu_lost = True
            out.append(Status(t, "imu", "lost", f"no heading for {t - self.last_heading.t:.1f} s"))
        if self.state in _GUIDED:
            out.extend(self._handle_guide(self.guide.tick(t), t))
        return self._note(out)

    # ------------------------------------------------------------------ actions

    def _handle_actions(self, actions: Iterable[Any], t: float) -> list[Record]:
        out: list[Record] = []
        for a in actions:
            if isinstance(a, Say):
                out.append(a)
            elif isinstance(a, StartNavigation):
                out.extend(self.navigate_to(a.t, a.destination_name))
            elif isinstance(a, CancelNavigation):
                out.extend(self.cancel(a.t))
            elif isinstance(a, RepeatLast):
                if self.state == "navigating":
                    out.extend(self.guide.repeat_last(t))
                elif self.last_say is not None:
                    s = self.last_say
                    out.append(Say(t, s.command, s.text, s.priority))
                else:
                    out.append(self._say(t, "nothing_to_repeat"))
            elif isinstance(a, WhereAmI):
                out.extend(self._where_am_i(t))
            else:
                log.debug("ignoring selector action %r", a)
        return self._note(out)

    def _handle_guide(self, outs: Iterable[Any], t: float) -> list[Record]:
        out: list[Record] = []
        for o in outs:
            if isinstance(o, Say):
                out.append(o)
                if o.command == "arrived":
                    self.state = "arrived"
                    self.counters["arrivals"] = self.counters.get("arrivals", 0) + 1
            elif isinstance(o, ReplanRequest):
                out.extend(self._replan_from(o.t, (o.x_m, o.y_m), reason=o.reason))
        return self._note(out)

    def _say(self, t: float, key: str, priority: Priority = Priority.INFO, **fields: Any) -> Say:
        try:
            text = self.catalog.text(key, self.lang, **fields)
        except (KeyError, ValueError):
            text = key.replace("_", " ")
        return Say(t, key, text, priority)

    def _destination(self, name: str) -> Any:
        for d in self.navmap.destinations:
            if d.name == name:
                return d
        return None

    def _label(self, dest: Any) -> str:
        spoken = getattr(dest, "spoken", {}) or {}
        return spoken.get(self.lang) or spoken.get("en") or dest.name

    def _current_fix(self, t: float) -> Fix | None:
        f = self.last_valid_fix
        stale = getattr(getattr(self.guide, "params", None), "stale_fix_s", 2.0)
        if f is None or t - f.t > stale:
            return None
        return f

    @_mirrored
    def navigate_to(self, t: float, destination_name: str) -> list[Record]:
        """Start guidance to a named destination (what the start button does)."""
        out = self._advance(t, inclusive=False)
        self._t = max(self._t, t)
        dest = self._destination(destination_name)
        if dest is None:
            out.append(self._say(t, "no_destination"))
            return self._note(out)
        fix = self._current_fix(t)
        if fix is None:
            self._pending = _PendingStart(destination_name, t)
            self.destination = dest
            self.state = "waiting"
            out.append(self._say(t, "waiting_for_position"))
            return self._note(out)
        out.extend(self._start_trip(t, destination_name))
        return self._note(out)

    def _start_trip(self, t: float, destination_name: str) -> list[Record]:
        dest = self._destination(destination_name)
        fix = self.last_valid_fix
        assert dest is not None and fix is not None
        self.destination = dest
        result = self.planner.plan((fix.x_m, fix.y_m), (dest.x_m, dest.y_m))
        if not result.reachable:
            self.state = "idle"
            self.route = None
            self.guide.clear()
            log.warning("no route to %s: %s", dest.name, result.note)
            return [
                Route(t, dest.name, (), 0.0, result.expanded, "unreachable"),
                self._say(t, "no_route", Priority.SAFETY, destination=self._label(dest)),
            ]
        route = self._route_record(t, dest.name, result, "initial")
        self.route = route
        self.state = "navigating"
        out: list[Record] = [route]
        out.extend(self._handle_guide(self.guide.set_route(route, self._label(dest), t), t))
        return out

    def _route_record(self, t: float, goal: str, result: Any, reason: str) -> Route:
        return Route(
            t=t,
            goal=goal,
            waypoints=tuple((float(x), float(y)) for x, y in result.waypoints_xy),
            length_m=float(result.length_m),
            expanded=int(result.expanded),
            reason=reason,
            path=tuple((float(x), float(y)) for x, y in result.path_xy),
        )

    def _replan_from(self, t: float, xy: tuple[float, float], *, reason: str) -> list[Record]:
        if self.destination is None or self.state != "navigating":
            return []
        result = self.planner.move_start(xy)
        self.counters["replans"] = self.counters.get("replans", 0) + 1
        return self._adopt(t, result, reason)

    def _adopt(self, t: float, result: Any, reason: str) -> list[Record]:
        """Switch guidance to a new plan result (after a drift or a map change)."""
        dest = self.destination
        if not result.reachable:
            self.state = "idle"
            self.route = None
            self.guide.clear()
            return [
                Route(t, dest.name, (), 0.0, result.expanded, "unreachable"),
                self._say(t, "no_route", Priority.SAFETY, destination=self._label(dest)),
            ]
        route = self._route_record(t, dest.name, result, reason)
        self.route = route
        out: list[Record] = [route]
        # Same destination label: the guide keeps the trip going and says "the route has
        # changed" itself for a map change.
        out.extend(self._handle_guide(self.guide.set_route(route, self._label(dest), t), t))
        return out

    @_mirrored
    def cancel(self, t: float) -> list[Record]:
        """Stop guidance (what the cancel button does)."""
        self._pending = None
        was = self.state
        self.state = "idle"
        self.route = None
        self.guide.clear()
        if was in ("navigating", "waiting"):
            return [Status(t, "navigation", "cancelled", self.destination.name if self.destination else "")]
        return []

    @_mirrored
    def reload_map(self, t: float, navmap: Any) -> list[Record]:
        """The map file changed on disk: hand the planner the changed cells and replan if needed."""
        out = self._advance(t, inclusive=False)
        self._t = max(self._t, t)
        fix = self._current_fix(t)
        if self.state == "navigating" and fix is not None:
            self.planner.move_start((fix.x_m, fix.y_m))
        changed, result = self.planner.update_map(navmap)
        out.extend(self._adopt_anchors(t, navmap))
        self._adopt_free_space(navmap)
        self.navmap = navmap
        if hasattr(self.selector, "set_destinations"):
            self.selector.set_destinations(navmap.destinations)
        out.append(Status(t, "map", "reloaded", f"{changed} cells changed"))
        if self.state == "navigating" and result is not None and changed:
            out.extend(self._adopt(t, result, "map_change"))
        return self._note(out)

    def _adopt_free_space(self, navmap: Any) -> None:
        """Fixes keep respecting the map: the positioner gets the reloaded map's free space.

        Only when it was given one (positioning without a floor plan stays so).
        """
        pos = self.positioner
        if getattr(pos, "free_space", None) is None or not hasattr(pos, "set_free_space"):
            return
        from uwbnav.positioning.mapfit import free_space_for_map

        pos.set_free_space(free_space_for_map(navmap))

    def _adopt_anchors(self, t: float, navmap: Any) -> list[Record]:
        """Re-anchor positioning when a reloaded map moved its anchors.

        Fixes solved against stale anchor coordinates would be silently wrong, so the
        positioner is rebuilt with the new ones (same method and tunables) -- but only when its
        anchors came from the map; anchors given separately (``map.anchors``) stay.
        """
        old = list(getattr(self.navmap, "anchors", ()) or ())
        new = list(getattr(navmap, "anchors", ()) or ())
        pos = self.positioner
        if old == new or not new or not hasattr(pos, "anchors"):
            return []
        from uwbnav.anchors import usable_anchors

        try:
            if list(pos.anchors) != old:
                return []
            anchors = usable_anchors(new, str(getattr(navmap, "path", "new map")))
            self.positioner = type(pos)(
                anchors,
                method=pos.method,
                tag_height_m=pos.tag_height_m,
                calibration=pos.calibration,
                params=pos.params,
                free_space=getattr(pos, "free_space", None),
            )
        except ValueError as e:  # AnchorError: keep positioning on the old anchors
            log.warning("map reload: new anchors unusable (%s); positioning keeps the old ones", e)
            return [Status(t, "map", "anchors_rejected", str(e))]
        self.last_fix = self.last_valid_fix = None
        self._last_range_t.clear()
        self._missing_anchors.clear()
        return [Status(t, "positioning", "restarted", f"anchors changed: {', '.join(a.id for a in anchors)}")]

    def _where_am_i(self, t: float) -> list[Record]:
        if self.state == "navigating":
            return list(self.guide.where_am_i(t))
        fix = self._current_fix(t)
        if fix is None:
            return [self._say(t, "position_unknown")]
        best = None
        for d in self.navmap.destinations:
            dist = math.hypot(d.x_m - fix.x_m, d.y_m - fix.y_m)
            if best is None or dist < best[0]:
                best = (dist, d)
        if best is None:
            return [self._say(t, "position_unknown")]
        return [self._say(t, "nearest_place", destination=self._label(best[1]), distance=round(best[0], 1))]

    # ------------------------------------------------------------------ state

    def snapshot(self) -> dict[str, Any]:
        """JSON-able state for ``check`` and the status page."""
        fix = self.last_fix
        return {
            "t": self._t if math.isfinite(self._t) else None,
            "state": self.state,
            "destination": self.destination.name if self.destination else None,
            "fix": fix.to_dict() if fix else None,
            "bearing_deg": self.bearing_deg,
            "route": self.route.to_dict() if self.route else None,
            "last_say": self.last_say.to_dict() if self.last_say else None,
            "anchor_last_range_t": dict(self._last_range_t),
            "missing_anchors": sorted(self._missing_anchors),
            "imu_calib": list(self._imu_calib) if self._imu_calib else None,
            # standing / walking / unknown from the helmet's linear acceleration: shows the IMU's
            # acceleration arrives (unknown without it) and what the wearer is doing
            "gait": self._gait_state(self._t),
            "counters": dict(self.counters),
        }

    def _gait_state(self, t: float) -> str | None:
        """The helmet's stand/walk state at ``t``; None without a detector (or a time)."""
        gait = getattr(self.positioner, "gait", None)
        if gait is None or not math.isfinite(t):
            return None
        return str(gait.current(t))
