"""The asyncio daemon around the clock-free Navigator (docs/daemon.md).

Data path, all on the event loop thread::

    sources ──► App.handle ──► recorder ──► Navigator.feed ──► recorder + speaker (+ status hub)
    tick loop (~10 Hz) ───────► recorder ──► Navigator.tick ──► recorder + speaker (+ status hub)

Every call into the Navigator is written to the session log *before* it is made, as the record
itself or a control line (``tick``, ``ready``, ``source``, ``map``), and its outputs right after,
so the log is the exact sequence of Navigator calls: ``uwbnav replay`` repeats it and gets the
same spoken instructions.

Robustness: every source, the tick loop, the map watcher and the fsync loop run under a
:class:`Supervisor` (an exception is logged and that task restarted with capped backoff). A
source that says nothing for ``stale_after_s`` is announced once by voice (unless guidance,
mid-trip, already says "position lost") and reopened; the first record afterwards is announced
as back. ``WATCHDOG=1`` is sent from the tick loop itself, so a stuck loop is restarted by
systemd. SIGTERM/SIGINT stop speech, the tasks and the sources, then fsync and close the log.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import inspect
import logging
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from uwbnav.daemon.announce import ready_says, source_says
from uwbnav.daemon.mapwatch import MapChange, MapWatcher
from uwbnav.daemon.notify import Notifier
from uwbnav.daemon.supervisor import Supervisor, SupervisorEvent
from uwbnav.drivers.base import RecordSource
from uwbnav.records import Record, Say, Status

log = logging.getLogger(__name__)

#: How often the positioner's anchor choice goes to the UWB source (the driver sends a line
#: only when it changed, at most every 0.25 s itself).
ANCHOR_REQUEST_S = 0.25
#: A source's close() gets this long before it is abandoned (a driver stuck in a read).
CLOSE_TIMEOUT_S = 0.5
#: Once the stop budget is spent, each remaining shutdown step still gets this long.
MIN_STEP_S = 0.05


class AppClock:
    """The daemon's clock: ``time.monotonic()`` shifted so each run starts near t = 0."""

    def __init__(self, base: Callable[[], float] = time.monotonic) -> None:
        self._base = base
        self.t0 = base()

    def __call__(self) -> float:
        return self._base() - self.t0


@dataclass
class SourceSpec:
    """How the App runs one source.

    ``make`` builds a fresh source (called again on every restart). ``stale_after_s`` is the
    silence after which the source is declared lost (None: silence is normal, e.g. buttons).
    ``restamp``: the source keeps its own clock (a replay, the simulator) and its records are
    re-timed with the App clock on arrival. ``finite``: the source may end (a replay without
    loop); ending is then not a fault.
    """

    name: str
    make: Callable[[], RecordSource]
    stale_after_s: float | None = 2.0
    restamp: bool = False
    finite: bool = False
    backend: str = ""


@dataclass
class _SourceState:
    last_seen: float  # App clock
    lost: bool = False
    ended: bool = False
    records: int = 0
    source: RecordSource | None = None
    counters: dict[str, int] = field(default_factory=dict)


class App:
    """One daemon run. Build it with :func:`uwbnav.daemon.wiring.build_app` and ``await run()``."""

    def __init__(
        self,
        navigator: Any,
        sources: Sequence[SourceSpec],
        speaker: Any,
        recorder: Any,
        *,
        catalog: Any = None,
        lang: str = "en",
        notifier: Notifier | None = None,
        clock: Callable[[], float] | None = None,
        tick_hz: float = 10.0,
        ready_tone: bool = True,
        map_watcher: MapWatcher | None = None,
        hub: Any = None,
        status_server: Any = None,
        stop_timeout_s: float = 1.5,
        supervisor: Supervisor | None = None,
        watch_map: bool = True,
        reloader: Any = None,
        request_anchors: bool = False,
    ) -> None:
        self.nav = navigator
        self.specs = list(sources)
        self.speaker = speaker
        self.recorder = recorder
        self.catalog = catalog if catalog is not None else getattr(navigator, "catalog", None)
        self.lang = lang
        self.notifier = notifier or Notifier()
        self.clock = clock or AppClock()
        self.tick_s = 1.0 / tick_hz
        self.ready_tone = ready_tone
        self.map_watcher = map_watcher
        # The watcher also serves SIGHUP; it polls on its own only with map.watch.
        self.watch_map = watch_map
        self.reloader = reloader
        self._reload_task: asyncio.Task[None] | None = None
        self._reload_again = False
        self.reloads = 0
        self.hub = hub
        self.status_server = status_server
        self.stop_timeout_s = stop_timeout_s
        self.supervisor = supervisor or Supervisor(on_event=self._on_supervisor_event)
        if self.supervisor.on_event is None:
            self.supervisor.on_event = self._on_supervisor_event
        self.ready = False
        self.errors = 0
        self._last_t = 0.0
        self._sources: dict[str, _SourceState] = {}
        self._stop: asyncio.Event | None = None
        self._stop_reason = ""
        self._last_watchdog = -1e9
        self._bg: set[asyncio.Task[Any]] = set()
        #: uwb.anchor_select = "map": hand the positioner's anchor choice to the UWB source.
        self.request_anchors = request_anchors
        self._next_anchor_request = -1e9

    # ------------------------------------------------------------------ lifecycle

    def request_stop(self, reason: str = "") -> None:
        """Ask the run to end (signal handlers and tests call this)."""
        self._stop_reason = reason or "stop requested"
        if self._stop is not None:
            self._stop.set()

    async def run(self) -> int:
        """Run until SIGTERM/SIGINT or :meth:`request_stop`; returns the exit code (0)."""
        self._stop = asyncio.Event()
        if self._stop_reason:
            self._stop.set()
        loop = asyncio.get_running_loop()
        installed = []
        for sig in (signal.SIGTERM, signal.SIGINT):
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                loop.add_signal_handler(sig, self.request_stop, signal.Signals(sig).name)
                installed.append(sig)
        # SIGHUP = reload, never stop (the daemon convention; systemd counts a SIGHUP death as
        # a clean exit, so Restart=on-failure would not even bring the helmet back).
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError, AttributeError):
            loop.add_signal_handler(signal.SIGHUP, self.request_reload, "SIGHUP")
            installed.append(signal.SIGHUP)
        try:
            now = self.clock()
            for spec in self.specs:
                self._sources[spec.name] = _SourceState(last_seen=now)
                self.supervisor.spawn(
                    f"source:{spec.name}",
                    self._source_runner(spec),
                    restart="on-failure" if spec.finite else "always",
                )
            self.supervisor.spawn("tick", self._tick_loop, restart="always")
            self.supervisor.spawn("fsync", self._fsync_loop, restart="always")
            if self.map_watcher is not None and self.watch_map:
                self.supervisor.spawn("mapwatch", self._map_loop, restart="always")
            # Pre-rendering speech can take seconds on a first boot: a stop request meanwhile
            # must not wait for it (systemd's TimeoutStopSec, the wearer's patience).
            if await self._unless_stopped(self._start_outputs()):
                await self._announce_ready()
            await self._stop.wait()
            log.info("stopping: %s", self._stop_reason)
        finally:
            await self._shutdown()
            for sig in installed:
                loop.remove_signal_handler(sig)
        return 0

    def request_reload(self, reason: str = "SIGHUP") -> None:
        """Re-read the map and the config (the SIGHUP handler); a reload running now runs once more."""
        if self._stop is None or self._stop.is_set():
            return
        if self._reload_task is not None and not self._reload_task.done():
            self._reload_again = True
            return
        self._reload_task = asyncio.ensure_future(self._reload(reason))
        self._bg.add(self._reload_task)
        self._reload_task.add_done_callback(self._bg.discard)

    async def _reload(self, reason: str) -> None:
        while True:
            self._reload_again = False
            try:
                await self._reload_once(reason)
            except Exception:  # a reload must never take the daemon down
                log.exception("%s: reload failed; running on as before", reason)
            if not self._reload_again:
                return

    async def _reload_once(self, reason: str) -> None:
        self.reloads += 1
        log.info("%s: reloading the map and the config", reason)
        self.notifier.status("reloading")
        map_state = "no map watcher"
        if self.map_watcher is not None:
            change = await asyncio.to_thread(self.map_watcher.check_now)
            if change is None:
                map_state = "unchanged"
                log.info("%s: map %s unchanged", reason, self.map_watcher.map_path)
            else:
                map_state = "reloaded" if change.accepted else "rejected"
                self._on_map_change(change)
        line: dict[str, Any] = {"t": self._now(), "type": "reload", "reason": reason, "map": map_state}
        if self.reloader is not None:
            res, new = await asyncio.to_thread(self.reloader.check)
            self.reloader.apply(self, res, new)
            line.update(res.to_line())
        self.recorder.write_line(line)
        self.notifier.status("ready" if self.ready else "starting")

    async def _unless_stopped(self, coro: Any) -> bool:
        """Run ``coro`` unless a stop is requested first (then cancel it); True if it completed."""
        assert self._stop is not None
        work = asyncio.ensure_future(coro)
        stop = asyncio.ensure_future(self._stop.wait())
        try:
            await asyncio.wait({work, stop}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            stop.cancel()
        if work.done():
            work.result()
            return True
        work.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await asyncio.wait_for(work, CLOSE_TIMEOUT_S)
        return False

    async def _start_outputs(self) -> None:
        start = getattr(self.speaker, "start", None)
        if start is not None:
            try:
                await _maybe_await(start())
            except Exception as e:  # no speech is bad, but the log and status page still help
                log.error("speech did not start: %s", e)
        if self.status_server is not None:
            try:
                await self.status_server.start()
            except Exception as e:
                log.error("status page did not start: %s", e)
                self.status_server = None

    async def _announce_ready(self) -> None:
        if self.ready_tone:
            tone = getattr(self.speaker, "tone", None)
            if tone is not None:
                try:
                    await _maybe_await(tone("ready"))
                except Exception as e:
                    log.warning("ready tone failed: %s", e)
        t = self._now()
        self.recorder.write_line({"t": t, "type": "ready"})
        self._emit(ready_says(t, self.catalog, self.lang))
        self.ready = True
        self.notifier.ready(status="ready")
        self._ping_watchdog(force=True)
        log.info("ready")

    async def _shutdown(self) -> None:
        """Speech first (the wearer must not hear a stale instruction), then everything else,
        all inside one ``stop_timeout_s`` budget; the log is always closed last."""
        deadline = time.monotonic() + self.stop_timeout_s

        def left(cap_s: float) -> float:
            # Never zero: every part still gets a moment to let go of its device.
            return max(MIN_STEP_S, min(cap_s, deadline - time.monotonic()))

        self.notifier.stopping()
        stop = getattr(self.speaker, "stop", None)
        if stop is not None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(_maybe_await(stop()), left(CLOSE_TIMEOUT_S))
        await self.supervisor.stop(left(self.stop_timeout_s))
        for task in list(self._bg):
            task.cancel()
        # Concurrently: three stuck drivers must not cost three timeouts.
        await asyncio.gather(
            *(
                self._close_source(name, st.source, left(CLOSE_TIMEOUT_S))
                for name, st in self._sources.items()
                if st.source is not None
            )
        )
        if self.status_server is not None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self.status_server.stop(), left(CLOSE_TIMEOUT_S))
        close = getattr(self.speaker, "close", None)
        if close is not None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(_maybe_await(close()), left(CLOSE_TIMEOUT_S))
        t = self._now()
        self.recorder.write(Status(t, "daemon", "stopped", self._stop_reason))
        self.recorder.close()
        self.notifier.close()

    # ------------------------------------------------------------------ sources

    def _source_runner(self, spec: SourceSpec) -> Callable[[], Any]:
        async def run_once() -> None:
            st = self._sources[spec.name]
            src = spec.make()
            st.source = src
            try:
                async for rec in src:
                    self.handle(spec, rec)
                if spec.finite:
                    st.ended = True
                    self._source_event(spec.name, "ended", "the log ended")
            finally:
                st.source = None
                await self._close_source(spec.name, src)

        return run_once

    async def _close_source(self, name: str, src: RecordSource, timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        try:
            await asyncio.wait_for(src.close(), timeout_s)
        except Exception as e:  # also TimeoutError: the driver is stuck, leave it
            log.warning("closing source %s: %s", name, e or type(e).__name__)

    def handle(self, spec: SourceSpec, rec: Record) -> None:
        """One record from a source: stamp, log, feed, speak. Never raises."""
        st = self._sources.get(spec.name)
        if spec.restamp:
            rec = dataclasses.replace(rec, t=self._now())
        elif not rec.t >= self._last_t:  # also NaN: the Navigator needs non-decreasing t
            rec = dataclasses.replace(rec, t=self._last_t)
        self._last_t = rec.t
        if st is not None:
            st.last_seen = self.clock()
            st.records += 1
            if st.lost:
                st.lost = False
                self._source_event(spec.name, "ok", "records again", was="lost")
        self.recorder.write(rec)
        # The status page shows raw sensor health (range circles and ages, IMU calibration),
        # so inputs are published as well as the navigator's outputs.
        self._publish(rec)
        self._emit(self._call(self.nav.feed, rec))

    def _source_event(self, name: str, state: str, detail: str, **extra: Any) -> None:
        line = {"t": self._now(), "type": "source", "source": name, "state": state, "detail": detail, **extra}
        self.recorder.write_line(line)
        self._publish(Status(line["t"], f"source:{name}", state, detail))
        self._emit(source_says(line, str(getattr(self.nav, "state", "")), self.catalog, self.lang))

    def _check_silence(self, now: float) -> None:
        for spec in self.specs:
            st = self._sources[spec.name]
            if spec.stale_after_s is None or st.ended:
                continue
            silent = now - st.last_seen
            if silent < spec.stale_after_s:
                continue
            if not st.lost:
                st.lost = True
                log.warning("source %s silent for %.1f s; reopening it", spec.name, silent)
                self._source_event(spec.name, "lost", f"no records for {silent:.1f} s")
            # Reopen and give the new run a full stale period before trying again.
            self.supervisor.kick(f"source:{spec.name}", f"silent for {silent:.1f} s")
            st.last_seen = now

    def _on_supervisor_event(self, ev: SupervisorEvent) -> None:
        if ev.kind == "failed" and ev.name.startswith("source:"):
            name = ev.name.split(":", 1)[1]
            line = {"t": self._now(), "type": "source", "source": name, "state": "error", "detail": ev.detail}
            self.recorder.write_line(line)
            self._publish(Status(line["t"], ev.name, "error", ev.detail))

    # ------------------------------------------------------------------ periodic work

    async def _tick_loop(self) -> None:
        next_at = time.monotonic()
        while True:
            next_at += self.tick_s
            delay = next_at - time.monotonic()
            if delay < -1.0:  # the loop was blocked for a long time: do not burst-tick
                next_at = time.monotonic()
                delay = 0.0
            await asyncio.sleep(max(0.0, delay))
            t = self._now()
            self.recorder.write_line({"t": t, "type": "tick"})
            self._emit(self._call(self.nav.tick, t))
            self._check_silence(self.clock())
            self._send_anchor_choice()
            self._ping_watchdog()

    def _send_anchor_choice(self) -> None:
        """Every ``ANCHOR_REQUEST_S``: ``Positioner.preferred_anchors()`` to the UWB source.

        Only with ``request_anchors`` (``uwb.anchor_select = "map"``) and a source that has
        ``request_anchors`` (the UART bridge; it decides whether its firmware takes the line).
        Never raises: a failure is logged and guidance goes on with the firmware's own choice.
        """
        if not self.request_anchors:
            return
        now = self.clock()
        if now < self._next_anchor_request:
            return
        self._next_anchor_request = now + ANCHOR_REQUEST_S
        st = self._sources.get("uwb")
        send = getattr(st.source, "request_anchors", None) if st is not None else None
        pos = getattr(self.nav, "positioner", None)
        if send is None or pos is None:
            return
        try:
            send(pos.preferred_anchors())
        except Exception as e:
            log.warning("anchor request failed: %s", e or type(e).__name__)

    def _ping_watchdog(self, force: bool = False) -> None:
        interval = self.notifier.watchdog_interval_s
        if interval is None or not self.ready:
            return
        now = time.monotonic()
        if force or now - self._last_watchdog >= interval:
            self._last_watchdog = now
            self.notifier.watchdog()

    async def _fsync_loop(self) -> None:
        # On a fixed schedule, not "sleep after each fsync", so a slow card cannot stretch the
        # interval past fsync_interval_s (the power-cut loss bound).
        interval = float(getattr(self.recorder, "fsync_interval_s", 1.0))
        next_at = time.monotonic()
        while True:
            next_at += interval
            if next_at < time.monotonic():  # an fsync took longer than the interval
                next_at = time.monotonic()
            await asyncio.sleep(next_at - time.monotonic())
            begin = getattr(self.recorder, "begin_sync", None)
            if begin is None:
                self.recorder.sync()
                continue
            fd = begin()
            if fd is not None:
                await asyncio.to_thread(self.recorder.finish_sync, fd)

    async def _map_loop(self) -> None:
        assert self.map_watcher is not None
        await self.map_watcher.run(self._on_map_change)

    def _on_map_change(self, change: MapChange) -> None:
        t = self._now()
        path = str(self.map_watcher.map_path) if self.map_watcher else ""
        if not change.accepted:
            self.recorder.write_line(
                {
                    "t": t,
                    "type": "map",
                    "state": "rejected",
                    "path": path,
                    "sha256": change.sha256,
                    "reason": change.reason,
                }
            )
            self._publish(Status(t, "map", "rejected", change.reason))
            return
        self.recorder.write_line(
            {"t": t, "type": "map", "state": "reloaded", "path": path, "sha256": change.sha256}
        )
        old_anchors = getattr(getattr(self.nav, "navmap", None), "anchors", None)
        new_anchors = getattr(change.navmap, "anchors", None)
        if old_anchors is not None and new_anchors is not None and list(old_anchors) != list(new_anchors):
            # The navigator re-anchors positioning (fixes restart); worth a line in the journal.
            log.warning("map %s: the anchors changed; positioning restarts with the new ones", path)
        self._emit(self._call(self.nav.reload_map, t, change.navmap))
        if self.status_server is not None and hasattr(self.status_server, "set_map"):
            try:
                from uwbnav.web import navmap_payload

                self.status_server.set_map(
                    navmap_payload(
                        change.navmap,
                        getattr(self.nav.planner, "inflated", None),
                        heading_offset_deg=getattr(self.nav, "heading_offset_deg", 0.0),
                    )
                )
            except Exception:  # the page is a convenience; guidance must go on
                log.exception("status page: could not publish the reloaded map")

    # ------------------------------------------------------------------ outputs

    def _now(self) -> float:
        """The App clock, never behind anything already logged (every logged t is non-decreasing)."""
        self._last_t = max(self.clock(), self._last_t)
        return self._last_t

    def _call(self, fn: Callable[..., list[Record]], *args: Any) -> list[Record]:
        try:
            return list(fn(*args))
        except Exception:  # one bad record must not end guidance
            self.errors += 1
            log.exception("navigator failed in %s", getattr(fn, "__name__", fn))
            return []

    def _emit(self, outs: Sequence[Record]) -> None:
        for rec in outs:
            self.recorder.write(rec)
            self._publish(rec)
            if isinstance(rec, Say):
                self._speak(rec)

    def _speak(self, say: Say) -> None:
        try:
            res = self.speaker.say(say)
        except Exception as e:
            log.error("speech failed for %r: %s", say.command, e)
            return
        if inspect.isawaitable(res):
            task = asyncio.ensure_future(res)
            self._bg.add(task)
            task.add_done_callback(self._speech_done)

    def _speech_done(self, task: asyncio.Task[Any]) -> None:
        self._bg.discard(task)
        if not task.cancelled() and task.exception() is not None:
            log.error("speech failed: %s", task.exception())

    def _publish(self, rec: Record) -> None:
        if self.hub is None:
            return
        try:
            self.hub.publish(rec.to_dict())
        except Exception:  # the status page must never take guidance down
            log.debug("status hub publish failed", exc_info=True)

    def snapshot(self) -> dict[str, Any]:
        """The Navigator's snapshot plus the daemon's own view of sources and tasks."""
        snap = dict(self.nav.snapshot()) if hasattr(self.nav, "snapshot") else {}
        snap["daemon"] = {
            "ready": self.ready,
            "errors": self.errors,
            "sources": {
                n: {"lost": s.lost, "ended": s.ended, "records": s.records} for n, s in self._sources.items()
            },
            "tasks": {
                n: {"runs": ts.runs, "failures": ts.failures, "last_error": ts.last_error}
                for n, ts in self.supervisor.tasks.items()
            },
        }
        return snap


async def _maybe_await(x: Any) -> Any:
    if inspect.isawaitable(x):
        return await x
    return x
