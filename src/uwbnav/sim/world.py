"""The simulated world: the true room, the person in it, and the sensors that observe them.

:class:`SimWorld` owns the ground truth (the occupancy of the room as it really is, the
walker's true pose) and the sensor models (radio, IMU). :meth:`SimWorld.advance` moves
simulated time forward in small physics steps and returns the sensor records produced
meanwhile, in time order, exactly as the drivers would deliver them to the daemon.

The world does not know about the daemon. Whoever runs it (a trial, the ``sim`` sources of the
live daemon) feeds the records to the navigator and hands what the navigator says back to
:meth:`SimWorld.hear`, which plays it through the world's :class:`SpeechChannel` (the speaker's
queue rules, each phrase taking its airtime): the walker hears a phrase only once it has been said.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.drivers.speech.channel import Played, SpeechChannel
from uwbnav.planning.params import PlanningParams
from uwbnav.records import Heading, Range, Record, Say
from uwbnav.sim.collision import Occupancy, body_collides
from uwbnav.sim.imu import Imu, ImuParams, Motion
from uwbnav.sim.radio import Radio, RadioParams
from uwbnav.sim.walker import Walker, WalkerParams

#: The host sends the bridge its anchor list at most this often (a short serial line; the
#: estimate moves a few cm in between).
ANCHOR_REQUEST_S = 0.25

#: Unless told otherwise, the body is the planner's (``planning.body_radius_m``), declared there once.
_BODY_RADIUS_M = PlanningParams().body_radius_m

#: Physics step. 20 ms moves a fast walker 2 cm, a fifth of a map cell, so no collision with a
#: single cell is stepped over, and turns at 70°/s advance 1.4° a step.
PHYSICS_DT_S = 0.02


@dataclass(frozen=True)
class WorldParams:
    """Everything about the simulated world that is not the room itself."""

    radio: RadioParams = field(default_factory=RadioParams)
    imu: ImuParams = field(default_factory=ImuParams)
    walker: WalkerParams = field(default_factory=WalkerParams)
    tag_height_m: float = 1.7  # helmet-mounted tag
    #: the body circle for collisions: the planner's one value (:func:`uwbnav.sim.trip.world_params`)
    body_radius_m: float = _BODY_RADIUS_M
    heading_offset_deg: float = 0.0  # what the daemon's config adds to the raw yaw


@dataclass
class Collision:
    """Where and when the body first touched something solid."""

    t: float
    x_m: float
    y_m: float


def make_rngs(seed: int, n: int = 4) -> list[np.random.Generator]:
    """Independent generators for the world's parts from one seed (stable across numpy versions)."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]


class SimWorld:
    """The true room, the person and the sensors, advanced by simulated time."""

    def __init__(
        self,
        occupancy: Occupancy,
        anchors: Sequence[Anchor],
        walker: Walker,
        params: WorldParams,
        *,
        radio_rng: np.random.Generator,
        imu_rng: np.random.Generator,
        t0: float = 0.0,
        speech: SpeechChannel | None = None,
    ) -> None:
        self.occupancy = occupancy
        self.anchors = list(anchors)
        self.walker = walker
        self.params = params
        self.t = float(t0)
        self.radio = Radio(self.anchors, occupancy, params.radio, radio_rng, t0=t0)
        self.imu = Imu(params.imu, imu_rng, heading_offset_deg=params.heading_offset_deg, t0=t0)
        self.collision: Collision | None = None
        self.track: list[tuple[float, float, float, float]] = [
            (t0, walker.x_m, walker.y_m, walker.bearing_deg)
        ]
        self.heard: list[Say] = []
        # The person's ears: what the daemon says is played by the speaker's own rules and heard
        # when each phrase ends; nothing reaches the walker any other way.
        if speech is None:
            from uwbnav.drivers.speech.durations import PhraseDurations

            speech = SpeechChannel(PhraseDurations("en").duration_s, "en")
        self.speech = speech
        #: called with each phrase the person heard (besides the walker itself)
        self.listeners: list[Callable[[Say], None]] = []
        #: The daemon's anchor choice for the bridge (``uwb.anchor_select = "map"``): called
        #: before exchanges, at most every :data:`ANCHOR_REQUEST_S`; None = the firmware chooses.
        self.anchor_request: Callable[[], Sequence[str]] | None = None
        self._next_request_t = -math.inf

    @property
    def tag_xyz(self) -> tuple[float, float, float]:
        """The tag's true position (on the helmet, above the body centre)."""
        return (self.walker.x_m, self.walker.y_m, self.params.tag_height_m)

    def set_occupancy(self, occupancy: Occupancy) -> None:
        """Furniture moved in the real room."""
        self.occupancy = occupancy
        self.radio.set_occupancy(occupancy)

    def hear(self, say: Say) -> None:
        """The daemon said ``say`` (at ``say.t``): it goes to the speaker; the person hears it when it ends."""
        self._deliver(self.speech.push(say))

    def _deliver(self, played: list[Played]) -> None:
        for p in played:
            heard = p.heard_say
            if heard is not None:
                self.heard.append(heard)
                self.walker.hear(heard)
                for listener in self.listeners:
                    listener(heard)

    def colliding(self) -> bool:
        """True when the body circle touches a solid cell now."""
        return body_collides(self.occupancy, self.walker.x_m, self.walker.y_m, self.params.body_radius_m)

    def advance(self, t_end: float) -> list[Record]:
        """Move time to ``t_end``; the sensor records produced meanwhile, in time order."""
        out: list[Record] = []
        while self.t < t_end - 1e-12:
            t_next = min(self.t + PHYSICS_DT_S, t_end)
            dt = t_next - self.t
            self._deliver(self.speech.advance(t_next))
            moved = self.walker.moving or self.walker.mode in ("rotating",)
            self.walker.step(t_next, dt)
            if moved or self.walker.moving:
                self.track.append((t_next, self.walker.x_m, self.walker.y_m, self.walker.bearing_deg))
                if self.collision is None and self.colliding():
                    self.collision = Collision(t_next, self.walker.x_m, self.walker.y_m)
            out.extend(self._sense(t_next))
            self.t = t_next
        return out

    def _sense(self, t_until: float) -> list[Record]:
        recs: list[Record] = []
        while True:
            t_r, t_h = self.radio.next_t, self.imu.next_t
            if min(t_r, t_h) > t_until:
                break
            if t_r <= t_h:
                if self.anchor_request is not None and t_r >= self._next_request_t:
                    self._next_request_t = t_r + ANCHOR_REQUEST_S
                    self.radio.request(self.anchor_request())
                r: Range | None = self.radio.measure(self.tag_xyz, self.walker.bearing_deg)
                if r is not None:
                    recs.append(r)
            else:
                w = self.walker
                motion = Motion(w.speed_now_mps, on_spot=w.mode == "rotating")
                h: Heading = self.imu.measure(w.bearing_deg, motion)
                recs.append(h)
        return recs

    def true_distance_to(self, x_m: float, y_m: float) -> float:
        """Horizontal distance from the walker's true position to a point."""
        return math.hypot(self.walker.x_m - x_m, self.walker.y_m - y_m)
