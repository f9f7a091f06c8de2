"""What the guide's rules share: the person, the speaker, the map probe and the trip's state.

Three kinds of state, each with its own lifetime:

* the person and the world (:class:`GuideContext`'s services): kept across trips -- the
  measured motion, the learnt reaction delays and pace, the speaker's timing, the map probe;
* :class:`TripProgress`: one trip -- the route, how far along it the user is, pending notices,
  re-routing and loss bookkeeping; reset by a new trip, kept through a silent re-route;
* :class:`Steering`: the instruction being carried out -- a turn under watch, when the last
  prompt is heard, how often a way was looked for; reset whenever the trip starts over from a
  standing user (a new trip, a loss, arrival, "Stop.").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from uwbnav.guidance.actions import ReplanRequest
from uwbnav.guidance.clearance_probe import ClearanceProbe
from uwbnav.guidance.motion import Motion
from uwbnav.guidance.params import GuidanceParams
from uwbnav.guidance.reaction import ReactionEstimator
from uwbnav.guidance.route_geometry import RouteGeometry
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.turn_watch import TurnWatch
from uwbnav.guidance.voice import Voice
from uwbnav.records import Say

#: what the rules emit: words and tones, and requests for a new route
Out = Say | ReplanRequest

NEG_INF = -math.inf


@dataclass
class TripProgress:
    """One trip: the route and how far along it the user is (see the module docstring)."""

    geom: RouteGeometry | None = None
    dest: str = ""  # the destination's spoken name
    k: int = 0  # index of the next waypoint
    s: float = 0.0  # progress along the route (arc length, m), never backwards
    xtrack: float = 0.0  # signed distance off the route, m
    arrive_run: int = 0  # consecutive fixes that say "arrived"
    callouts: set[float] = field(default_factory=set)  # goal distances already called out
    prev_remaining: float | None = None
    pending_info: tuple[str, dict[str, Any], float] | None = None  # key, fields, since
    off_since: float | None = None  # off the route since
    replan_t: float | None = None  # a route asked for at, none come yet
    corners_done: set[int] = field(default_factory=set)  # waypoints whose turn was said
    lost_reason: str | None = None  # "position" | "heading" while LOST
    lost_said_t: float = NEG_INF
    arrived_heard_t: float | None = None  # the arrival earcon heard; the walk on is watched
    watch_alert_heard_t: float | None = None  # the alert after arrival heard
    watch_from: tuple[float, float] | None = None  # where they should have stood by then


@dataclass
class Steering:
    """The instruction being carried out (see the module docstring)."""

    watch: TurnWatch | None = None  # the turn being carried out
    quiet_until: float = NEG_INF  # no direction prompt before this (one is being carried out)
    go_heard_t: float | None = None  # "go" heard; the user should set off
    halt_heard_t: float | None = None  # "Stop." heard
    orient_tries: int = 0  # looks for a way in a row that did not send them off
    # (heard, sign, choice delay) of the chime that ended a turn: for learning the simple delay
    chime_heard: tuple[float, int, float] | None = None
    dir_heard_t: float = NEG_INF  # when the last direction prompt is (was) heard
    chime_turn: tuple[float, float, float] | None = None  # (start t, start heading, asked deg) of that turn
    still_t: float | None = None  # the heading has not moved since
    settle_from_t: float | None = None  # since when a send-off waits for the stand point to settle
    # (route, map probe, rounded pose, bearing): the standing user's far way, computed once
    far_cache: tuple[RouteGeometry, ClearanceProbe, tuple[float, float, float], float] | None = None


class GuideContext:
    """The services and state every rule reads and changes (one per :class:`Guide`)."""

    def __init__(self, params: GuidanceParams, voice: Voice) -> None:
        self.p = params
        self.voice = voice
        self.motion = Motion()
        self.probe = ClearanceProbe()
        # the user, learnt across trips: reaction delays, cruising speed
        self.reaction = ReactionEstimator(prior_s=1.0, prior_speed_mps=params.nominal_speed_mps)
        self.state = TripState.IDLE
        self.trip = TripProgress()
        self.steer = Steering()

    @property
    def geom(self) -> RouteGeometry:
        """The trip's route; only asked for while a trip has one."""
        g = self.trip.geom
        assert g is not None
        return g

    def reset_steering(self) -> None:
        """Forget the instruction being carried out: the next one starts from a standing user."""
        self.steer = Steering()

    def to_orient(self) -> None:
        """Look for a way again from where the user faces (any turn under watch is over)."""
        self.state = TripState.ORIENT
        self.steer.watch = None
        self.steer.go_heard_t = None

    @property
    def active(self) -> bool:
        """A trip is under way or waiting for its position or direction to come back."""
        return self.state.navigating or self.state == TripState.LOST
