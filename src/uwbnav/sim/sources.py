"""The ``sim`` backends of ``uwbnav run``: UWB, IMU and buttons from one shared simulated world.

``uwbnav run --config examples/sim.toml`` runs the real :class:`~uwbnav.daemon.app.App` on these
sources. One :class:`SimSession` per config holds the world; its stepper task advances it in
physics steps paced against the wall clock (``[sim] speed``: 1 = real time) and hands each
record to the source of its kind. The simulated person hears what the daemon says through
:meth:`SimSession.hear` — the wiring routes every ``Say`` there (:meth:`SimSession.tap_speaker`
wraps the speaker) — and presses the buttons like a person: *select* until the wanted
destination's name is announced, then *start*; when the trip ends (*cancel* after a timeout) a
pause of ``[sim] pause_s`` and the next trip, until ``[sim] trips`` trips (0 = forever).

Trips follow the rules of the batch (:mod:`uwbnav.sim.trip`): the person starts where a batch
trip would, settles for the same time before the first trip, walks to destinations the same
rule picks (from where they stand), and a trip ends the same ways, with the same timeout.

Records carry the session's simulated time. At ``speed`` ≠ 1 the App must use
:attr:`SimSession.clock` as its clock so guidance timers run in the same time as the walker.

Not modelled here (see the trial runner for the batch version): the map changing on disk.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
import weakref
from collections.abc import AsyncIterator, Callable
from typing import Any

from uwbnav.drivers.base import RecordSource
from uwbnav.errors import MapError
from uwbnav.records import ButtonEvent, Heading, Range, Record, Say
from uwbnav.sim.clock import PacedClock
from uwbnav.sim.trip import (
    MIN_TRIP_M,
    SETTLE_S,
    Trip,
    optimal_walk,
    pick_destination,
    sample_trip,
    start_bearing_deg,
    world_params,
)
from uwbnav.sim.walker import Walker
from uwbnav.sim.world import PHYSICS_DT_S, SimWorld, WorldParams, make_rngs

log = logging.getLogger(__name__)

#: The person gives up selecting after this many presses past the list length.
SELECT_SLACK = 2

# id(cfg) -> (weak reference to that cfg, its session). The weak reference guards against a
# new config object reusing a freed id and silently getting an old world.
_SESSIONS: dict[int, tuple[weakref.ref, SimSession]] = {}


class SimSession:
    """One simulated world shared by the three ``sim`` sources of a daemon run."""

    def __init__(
        self,
        navmap: Any,
        *,
        seed: int = 0,
        speed: float = 1.0,
        pause_s: float = 3.0,
        trips: int = 0,
        params: WorldParams | None = None,
        lang: str = "en",
        wall: Callable[[], float] = time.monotonic,
        speech: Any = None,
        planning: Any = None,
        arrival_radius_m: float | None = None,
    ) -> None:
        from uwbnav.planning import PlanningParams, RoutePlanner
        from uwbnav.sim.trial import room_occupancy

        self.navmap = navmap
        self.params = params or WorldParams()
        if arrival_radius_m is None:
            from uwbnav.guidance import GuidanceParams

            arrival_radius_m = GuidanceParams().arrival_radius_m
        self.arrival_radius_m = float(arrival_radius_m)
        # Simulated time starts at the wall (App) clock's now, so at speed 1 they coincide.
        t0 = float(wall())
        self.clock = PacedClock(speed, t0, wall=wall)
        self.pause_s = pause_s
        self.trips_limit = trips
        self.lang = lang
        rng_world, rng_radio, rng_imu, rng_walker = make_rngs(seed, 4)
        self.rng = rng_world
        occ = room_occupancy(navmap, getattr(navmap, "path", None))
        #: ``(start, goal) -> metres`` of a perfect walk in the room: the trips' destinations and timeouts
        self.optimal = optimal_walk(
            RoutePlanner(navmap, params=planning or PlanningParams()), self.arrival_radius_m
        )
        self._first: tuple[Any, float] | None = None
        try:
            start, dest, optimal_m = sample_trip(
                rng_world, occ, occ, navmap, self.optimal, self.params.body_radius_m
            )
            self._first = (dest, optimal_m)
        except MapError as e:
            log.warning("sim: %s; the simulated person stands in the middle and makes no trip", e)
            x0, x1, y0, y1 = occ.extent_m
            start = ((x0 + x1) / 2, (y0 + y1) / 2)
        walker = Walker(start[0], start[1], start_bearing_deg(rng_walker), self.params.walker, rng_walker)
        anchors = list(navmap.anchors)
        self.world = SimWorld(
            occ, anchors, walker, self.params, radio_rng=rng_radio, imu_rng=rng_imu, t0=t0, speech=speech
        )
        self.world.listeners.append(self._on_heard)
        self.queues: dict[str, asyncio.Queue[Record]] = {}
        self.trips_done = 0
        self.collisions = 0
        #: how each trip ended, in order (:data:`uwbnav.sim.trip.OUTCOMES`)
        self.outcomes: list[str] = []
        self._task: asyncio.Task[None] | None = None
        self._trip_state = "pause" if self._first is not None else "finished"
        self._next_trip_t = t0 + SETTLE_S
        self._trip: Trip | None = None
        self._no_route = False
        self._presses = 0
        self._pending_buttons: list[tuple[float, str]] = []

    @classmethod
    def for_config(
        cls, cfg: Any, navmap: Any = None, *, wall: Callable[[], float] = time.monotonic
    ) -> SimSession:
        """The session of a config (created on first use, shared by the three backends)."""
        key = id(cfg)
        known = _SESSIONS.get(key)
        if known is None or known[0]() is not cfg:
            if navmap is None:
                from uwbnav.planning import load_map

                navmap = load_map(cfg.map.path)
            from uwbnav.daemon.wiring import build_speech_channel

            _SESSIONS[key] = (
                weakref.ref(cfg),
                cls(
                    navmap,
                    seed=int(cfg.sim.seed),
                    speed=float(cfg.sim.speed),
                    pause_s=float(cfg.sim.pause_s),
                    trips=int(cfg.sim.trips),
                    params=world_params(cfg),
                    lang=str(cfg.daemon.lang),
                    wall=wall,
                    speech=build_speech_channel(cfg),
                    planning=cfg.params["planning"],
                    arrival_radius_m=float(cfg.params["guidance"].arrival_radius_m),
                ),
            )
        return _SESSIONS[key][1]

    # ------------------------------------------------------------------ speech in

    def hear(self, say: Say) -> None:
        """The daemon said something (now, on the session's clock): it goes to the speaker.

        The person hears it when the phrase has been said (:meth:`_on_heard`).
        """
        self.world.hear(Say(self.clock.now, say.command, say.text, say.priority, say.tone))

    def _on_heard(self, say: Say) -> None:
        """The person heard a phrase to its end: the selection part of a trip reacts to it."""
        t = say.t
        if self._trip_state == "selecting" and say.command == "destination" and self._trip is not None:
            from uwbnav.guidance.selector import spoken_name

            wanted = spoken_name(self._trip.destination, self.lang)
            delay = float(self.rng.uniform(0.5, 1.5))
            if wanted.lower() in say.text.lower():
                self._pending_buttons.append((t + delay, "start"))
                self._trip_state = "navigating"
                self.world.walker.mode = "standing"
            elif self._presses < len(self.navmap.destinations) + SELECT_SLACK:
                self._pending_buttons.append((t + delay, "select"))
                self._presses += 1
            else:
                self._trip_state = "pause"
                self._next_trip_t = t + self.pause_s
        if say.command in ("no_route", "no_destination") and self._trip_state == "navigating":
            self._no_route = True

    def tap_speaker(self, speaker: Any) -> Any:
        """A speaker that lets the simulated person hear each ``Say`` before ``speaker`` voices it."""
        session = self

        class _Tap:
            def __getattr__(self, name: str) -> Any:
                return getattr(speaker, name)

            def say(self, say: Say) -> Any:
                session.hear(say)
                return speaker.say(say)

        return _Tap()

    # ------------------------------------------------------------------ stepping

    def queue(self, kind: str) -> asyncio.Queue[Record]:
        """The record queue of one source kind (``uwb``, ``imu``, ``buttons``)."""
        if kind not in self.queues:
            self.queues[kind] = asyncio.Queue(maxsize=2000)
        return self.queues[kind]

    def ensure_running(self) -> None:
        """Start the stepper task on the running loop if it is not running."""
        if self._task is None or self._task.done():
            self._task = asyncio.get_running_loop().create_task(self._run(), name="sim-world")

    async def stop(self) -> None:
        """Stop the stepper."""
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    def step(self) -> None:
        """One physics step of simulated time: world, trips, buttons (no waiting)."""
        t = self.clock.now + PHYSICS_DT_S
        prev = self.world.walker.xy
        recs = self.world.advance(t)
        self.clock.set(t)
        self._trips(t)  # a collision ends the trip under way, as in a batch
        if self.world.collision is not None:
            # A person who bumps into a table stops there; the world keeps going.
            self.collisions += 1
            log.warning("sim: the walker touched an obstacle at (%.2f, %.2f)", *self.world.walker.xy)
            self.world.walker.x_m, self.world.walker.y_m = prev
            self.world.walker.mode = "stopped"
            self.world.collision = None
        for rec in recs:
            self._put(
                "uwb" if isinstance(rec, Range) else "imu" if isinstance(rec, Heading) else "other", rec
            )
        due = [b for b in self._pending_buttons if b[0] <= t]
        self._pending_buttons = [b for b in self._pending_buttons if b[0] > t]
        for bt, name in due:
            if name == "start" and self._trip is not None and self._trip.started_t is None:
                self._trip.start(bt, self.world)  # the trip's clock runs from the start button
            self._put("buttons", ButtonEvent(bt, name, "press"))

    def _put(self, kind: str, rec: Record) -> None:
        q = self.queues.get(kind)
        if q is None:
            return
        if q.full():  # nobody reading (a source restarting): drop the oldest, like a UART FIFO
            q.get_nowait()
        q.put_nowait(rec)

    def _trips(self, t: float) -> None:
        w = self.world.walker
        if self._trip_state == "pause" and t >= self._next_trip_t:
            if self.trips_limit and self.trips_done >= self.trips_limit:
                self._trip_state = "finished"
                return
            if self._first is not None:
                got, self._first = self._first, None  # drawn with the start, as in a batch
            else:
                got = pick_destination(self.rng, w.xy, list(self.navmap.destinations), self.optimal)
            if got is None:
                log.warning(
                    "sim: no destination %.1f m or more away is reachable from (%.2f, %.2f)",
                    MIN_TRIP_M,
                    *w.xy,
                )
                self._trip_state = "finished"
                return
            self._trip = Trip(got[0], got[1], self.arrival_radius_m)
            self._no_route = False
            self._presses = 1
            self._trip_state = "selecting"
            self._pending_buttons.append((t, "select"))
        elif self._trip_state == "navigating" and self._trip is not None:
            ended = self._trip.ended(t, self.world, no_route=self._no_route)
            if ended == "timeout":
                self._pending_buttons.append((t, "cancel"))
            if ended is not None:
                self._end_trip(t, ended)

    def _end_trip(self, t: float, why: str) -> None:
        self.trips_done += 1
        self.outcomes.append(why)
        name = getattr(self._trip.destination, "name", "?") if self._trip is not None else "?"
        log.info("sim: trip %d to %s ended: %s", self.trips_done, name, why)
        self._trip_state = "pause"
        self._next_trip_t = t + self.pause_s
        self.world.walker.mode = "standing"
        self.world.walker.queue.clear()

    async def _run(self) -> None:
        while True:
            target = self.clock.now + PHYSICS_DT_S
            await self.clock.sleep_until(target)
            # Catch up in bounded bursts if the loop was busy, never more than 1 s at once.
            n = 0
            while self.clock.now + PHYSICS_DT_S <= self.clock.wall_target() + 1e-9 and n < 50:
                self.step()
                n += 1
            if n == 0:
                self.step()


class SimSource(RecordSource):
    """One kind of record (``uwb``, ``imu`` or ``buttons``) from a :class:`SimSession`."""

    backend = "sim"

    def __init__(self, session: SimSession, kind: str) -> None:
        super().__init__(clock=session.clock)
        self.session = session
        self.kind = kind
        self._closed = False

    async def records(self) -> AsyncIterator[Record]:
        """Yield the session's records of this kind as simulated time passes."""
        q = self.session.queue(self.kind)
        self.session.ensure_running()
        self.health.state = "ok"
        while not self._closed:
            rec = await q.get()
            self.health.count("records")
            yield rec

    async def close(self) -> None:
        """Stop yielding (the shared world keeps running for the other sources)."""
        self._closed = True
        await super().close()


def make_sim_source(
    cfg: Any, kind: str, navmap: Any = None, *, wall: Callable[[], float] = time.monotonic
) -> SimSource:
    """The ``sim`` backend of ``[uwb]``, ``[imu]`` or ``[buttons]`` (kind ``uwb``/``imu``/``buttons``)."""
    if kind not in ("uwb", "imu", "buttons"):
        raise ValueError(f"unknown sim source kind {kind!r}")
    return SimSource(SimSession.for_config(cfg, navmap, wall=wall), kind)
