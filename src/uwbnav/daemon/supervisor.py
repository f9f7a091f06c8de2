"""Keep the daemon's tasks alive: a task that raises is logged and restarted with capped backoff.

One failing part (a serial port that vanished, a bug in one driver) must never take the whole
daemon down: the user would lose guidance in the middle of a room. Each task runs a coroutine
made fresh by its factory; when it raises (or, for ``restart="always"``, returns) it is started
again after ``backoff_s(n)`` seconds, doubling up to a cap. A task that ran longer than
``stable_after_s`` counts as healthy again, so a fault once a day never waits the full cap.
:meth:`Supervisor.kick` cancels the current run of a task so that it restarts (used when a
source has gone silent and must be reopened).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

from uwbnav.errors import UwbnavError

log = logging.getLogger(__name__)

#: First retry delay. Short: most faults (a USB-serial re-enumeration, an I2C NACK) clear quickly.
BACKOFF_INITIAL_S = 0.5
#: Retry cap. Long enough not to spin on a dead device, short enough that a reconnected cable is
#: picked up while the user is still standing there (aioesphomeapi caps at 60 s; we walk).
BACKOFF_MAX_S = 10.0
#: A run this long resets the backoff.
STABLE_AFTER_S = 30.0

RESTART_POLICIES = ("always", "on-failure", "never")


def backoff_s(attempt: int, initial_s: float = BACKOFF_INITIAL_S, cap_s: float = BACKOFF_MAX_S) -> float:
    """Delay before restart number ``attempt`` (0-based): ``initial * 2**attempt``, capped."""
    return min(initial_s * (2.0 ** max(0, attempt)), cap_s)


@dataclass
class SupervisorEvent:
    """A supervised task failed, ended or was kicked, and what happens next."""

    name: str
    kind: str  # "failed" | "ended" | "kicked" | "gave_up"
    detail: str
    restart_in_s: float | None  # None: not restarted


@dataclass
class TaskState:
    """Bookkeeping of one supervised task (for ``snapshot`` and the status page)."""

    name: str
    restart: str
    runs: int = 0
    failures: int = 0
    last_error: str = ""
    running: bool = False
    attempt: int = field(default=0, repr=False)


class Supervisor:
    """Runs named tasks and restarts them according to their policy."""

    def __init__(
        self,
        *,
        backoff_initial_s: float = BACKOFF_INITIAL_S,
        backoff_max_s: float = BACKOFF_MAX_S,
        stable_after_s: float = STABLE_AFTER_S,
        on_event: Callable[[SupervisorEvent], None] | None = None,
    ) -> None:
        self.backoff_initial_s = backoff_initial_s
        self.backoff_max_s = backoff_max_s
        self.stable_after_s = stable_after_s
        self.on_event = on_event
        self.tasks: dict[str, TaskState] = {}
        self._runners: dict[str, asyncio.Task[None]] = {}
        self._current: dict[str, asyncio.Task[None]] = {}
        self._kicked: set[str] = set()
        self._stopping = False

    def spawn(
        self, name: str, factory: Callable[[], Awaitable[None]], *, restart: str = "on-failure"
    ) -> None:
        """Start supervising ``factory()`` under ``name`` (unique)."""
        if restart not in RESTART_POLICIES:
            raise ValueError(f"restart must be one of {RESTART_POLICIES}, got {restart!r}")
        if name in self._runners:
            raise ValueError(f"a task named {name!r} is already supervised")
        self.tasks[name] = TaskState(name, restart)
        self._runners[name] = asyncio.create_task(self._run(name, factory), name=f"supervise:{name}")

    def kick(self, name: str, reason: str = "") -> bool:
        """Cancel the current run of ``name`` so it restarts (with backoff); False if not running."""
        cur = self._current.get(name)
        if cur is None or cur.done():
            return False
        self._kicked.add(name)
        self.tasks[name].last_error = reason or "restarted"
        cur.cancel()
        return True

    def is_running(self, name: str) -> bool:
        """True while a run of ``name`` is in progress."""
        cur = self._current.get(name)
        return cur is not None and not cur.done()

    def _emit(self, ev: SupervisorEvent) -> None:
        if self.on_event is not None:
            try:
                self.on_event(ev)
            except Exception:  # a broken listener must not break supervision
                log.exception("supervisor event listener failed")

    async def _run(self, name: str, factory: Callable[[], Awaitable[None]]) -> None:
        st = self.tasks[name]
        while not self._stopping:
            started = time.monotonic()
            st.runs += 1
            st.running = True
            try:
                cur = asyncio.ensure_future(factory())
            except Exception as e:  # the factory itself failed (e.g. cannot build the source)
                cur = None
                err: BaseException | None = e
            else:
                self._current[name] = cur
                err = None
            kicked = False
            if cur is not None:
                try:
                    await cur
                except asyncio.CancelledError:
                    if name not in self._kicked or self._stopping:
                        cur.cancel()
                        st.running = False
                        raise
                    kicked = True
                except Exception as e:
                    err = e
            st.running = False
            kicked = kicked or name in self._kicked  # the run may swallow its cancellation
            self._kicked.discard(name)
            if self._stopping:
                return
            if time.monotonic() - started >= self.stable_after_s:
                st.attempt = 0
            if err is not None:
                st.failures += 1
                st.last_error = f"{type(err).__name__}: {err}"
                kind = "failed"
            elif kicked:
                kind = "kicked"
            else:
                kind = "ended"
                if st.restart != "always":
                    log.info("task %s ended", name)
                    self._emit(SupervisorEvent(name, kind, "", None))
                    return
            if st.restart == "never":
                log.error("task %s %s: %s; not restarted", name, kind, st.last_error, exc_info=err)
                self._emit(SupervisorEvent(name, "gave_up", st.last_error, None))
                return
            delay = backoff_s(st.attempt, self.backoff_initial_s, self.backoff_max_s)
            if err is not None:
                # The traceback once per streak, and never for our own errors, whose message
                # already says what to do: a device that stays unplugged would otherwise fill
                # the journal with the same stack every ten seconds.
                trace = st.attempt == 0 and not isinstance(err, UwbnavError)
                log.error(
                    "task %s failed: %s; restarting in %.1f s",
                    name,
                    st.last_error,
                    delay,
                    exc_info=err if trace else None,
                )
            else:
                log.warning("task %s %s; restarting in %.1f s", name, kind, delay)
            st.attempt += 1
            self._emit(SupervisorEvent(name, kind, st.last_error if kind != "ended" else "", delay))
            await asyncio.sleep(delay)

    async def stop(self, timeout_s: float = 1.0) -> None:
        """Cancel every task and wait for them (at most ``timeout_s``); idempotent."""
        self._stopping = True
        runners = [t for t in self._runners.values() if not t.done()]
        for t in runners:
            t.cancel()
        if runners:
            _done, pending = await asyncio.wait(runners, timeout=timeout_s)
            for t in pending:
                log.warning("task %s did not stop within %.1f s", t.get_name(), timeout_s)
        for cur in self._current.values():
            if not cur.done():
                cur.cancel()
