"""The speech sink interface and the one asyncio consumer every backend shares.

A :class:`Speaker` is fed from the asyncio loop (``say``/``tone`` are plain, non-blocking
calls); one consumer task pops the :class:`~uwbnav.drivers.speech.queue.UtteranceQueue` and
plays one utterance at a time as its own task, so a SAFETY prompt can cancel it mid-word. The
backends only implement how a tone or a phrase is played (and, optionally, how phrases are
prepared at start); the queue rules are the same for all of them, which is what makes the
:class:`~uwbnav.drivers.speech.recording.RecordingSpeaker` a faithful fake.

Health: ``"ok"``; ``"tones-only"`` (no TTS engine: every spoken item is replaced by the tone of
its priority, so the user still hears that something changed); ``"silent"`` (no audio player);
``"closed"``.
"""

from __future__ import annotations

import abc
import asyncio
import contextlib
import logging
from collections.abc import Mapping

from uwbnav.drivers.base import SourceHealth
from uwbnav.drivers.speech.queue import DEFAULT_MAX_LEN, PushResult, Utterance, UtteranceQueue
from uwbnav.drivers.speech.tones import TONE_NAMES
from uwbnav.records import Priority, Say

log = logging.getLogger(__name__)

#: the tone played before a spoken instruction, and instead of it in tones-only mode
PRIORITY_TONE: dict[Priority, str] = {
    Priority.SAFETY: "alert",
    Priority.ARRIVAL: "arrived",
    Priority.TURN: "notify",
    Priority.INFO: "notify",
}
#: SIGTERM budget is 0.5 s for the whole stop; the player gets this long to exit after SIGTERM
STOP_GRACE_S = 0.2


class Speaker(abc.ABC):
    """Base of every speech sink. All public methods are safe to call from the asyncio loop.

    :param pre_tone: play a short notification tone before each spoken instruction
        (Wayfindr sound design, audio wayfinding practice): ``notify`` for turns and information,
        ``alert`` for safety prompts, ``arrived`` for arrival.
    :param max_queue: bound of the utterance queue.
    """

    kind = "?"

    def __init__(self, *, pre_tone: bool = True, max_queue: int = DEFAULT_MAX_LEN) -> None:
        self.pre_tone = pre_tone
        self.health = SourceHealth(state="starting")
        self._queue = UtteranceQueue(max_queue)
        self._phrases: list[tuple[str, str, str]] = []  # (key, text, lang) to render at start
        self._current: Utterance | None = None
        self._play_task: asyncio.Task[None] | None = None
        self._consumer: asyncio.Task[None] | None = None
        self._wake: asyncio.Event | None = None
        self._speech_ok = True

    # -- backend hooks --------------------------------------------------------------------------
    async def _prepare(self) -> None:  # noqa: B027 - optional hook
        """Get ready to play (render the prerendered phrases); called once by :meth:`start`."""

    @abc.abstractmethod
    async def _play_tone(self, name: str) -> None:
        """Play one tone to the end; must stop promptly when cancelled."""

    @abc.abstractmethod
    async def _play_say(self, say: Say, lang: str) -> None:
        """Speak one phrase to the end; must stop promptly when cancelled."""

    async def _shutdown(self) -> None:  # noqa: B027 - optional hook
        """Release backend resources; called once by :meth:`close`."""

    def _on_finished(self, item: Utterance, completed: bool) -> None:  # noqa: B027 - optional hook
        """Called after each utterance; ``completed`` is False when it was cut or failed."""

    # -- public API -----------------------------------------------------------------------------
    async def start(self) -> None:
        """Start the consumer and prepare the phrases (in a worker thread); plays nothing."""
        if self._consumer is not None:
            return
        self._wake = asyncio.Event()
        self._consumer = asyncio.create_task(self._consume(), name=f"speaker-{self.kind}")
        await self._prepare()
        if self.health.state == "starting":
            self.health.state = "ok"
        if self._queue:
            self._wake.set()

    def prerender(self, phrases: Mapping[str, str], lang: str) -> None:
        """Register catalog phrases (key -> text) in ``lang`` to be prepared by :meth:`start`."""
        for key, text in phrases.items():
            if text:
                self._phrases.append((key, text, lang))

    def say(self, item: Say, lang: str) -> None:
        """Queue a spoken instruction by priority (see :mod:`uwbnav.drivers.speech.queue`)."""
        self._after_push(self._queue.push_say(item, lang, self._current))

    def tone(self, name: str) -> None:
        """Queue a tone: ``ready``, ``confirm``, ``alert``, ``arrived`` (or ``notify``)."""
        if name not in TONE_NAMES:
            raise ValueError(f"unknown tone {name!r}; known: {', '.join(TONE_NAMES)}")
        self._after_push(self._queue.push_tone(name, self._current))

    async def stop(self) -> None:
        """Cut what is playing and drop the queue (the SIGTERM path; returns within ~0.5 s)."""
        dropped = self._queue.clear()
        if dropped:
            self.health.count("dropped", len(dropped))
        await self._cut(wait=True)

    async def close(self) -> None:
        """Stop, end the consumer and release the backend; idempotent."""
        if self.health.state == "closed":
            return
        await self.stop()
        if self._consumer is not None:
            self._consumer.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._consumer
            self._consumer = None
        await self._shutdown()
        self.health.state = "closed"

    @property
    def playing(self) -> Utterance | None:
        """What is being played now."""
        return self._current

    @property
    def pending(self) -> list[Utterance]:
        """What is queued, in playing order."""
        return self._queue.items()

    async def wait_idle(self) -> None:
        """Wait until nothing is queued or playing (tests, the demo's last words)."""
        while self._current is not None or (self._queue and self._consumer is not None):
            await asyncio.sleep(0.005)

    # -- machinery ------------------------------------------------------------------------------
    def _after_push(self, res: PushResult) -> None:
        if res.replaced:
            self.health.count("replaced", len(res.replaced))
        if res.dropped:
            self.health.count("dropped", len(res.dropped))
            log.warning("speech queue full; dropped %s", ", ".join(u.label for u in res.dropped))
        if res.preempt:
            self.health.count("preempted")
            task = self._play_task
            if task is not None and not task.done():
                task.cancel()
        if self._wake is not None:
            self._wake.set()

    async def _cut(self, *, wait: bool) -> None:
        task = self._play_task
        if task is None or task.done():
            return
        task.cancel()
        if wait:
            await asyncio.wait({task}, timeout=STOP_GRACE_S + 0.25)

    async def _play(self, item: Utterance) -> None:
        if item.tone is not None:
            await self._play_tone(item.tone)
            return
        assert item.say is not None
        if item.say.tone is not None:
            await self._play_tone(item.say.tone)  # an instruction that is a chime, not words
            return
        if not self._speech_ok:
            await self._play_tone(PRIORITY_TONE[item.priority])
            return
        if self.pre_tone:
            await self._play_tone(PRIORITY_TONE[item.priority])
        await self._play_say(item.say, item.lang)

    async def _consume(self) -> None:
        assert self._wake is not None
        while True:
            item = self._queue.pop()
            if item is None:
                self._wake.clear()
                await self._wake.wait()
                continue
            self._current = item
            self._play_task = asyncio.create_task(self._play(item))
            try:
                await asyncio.wait({self._play_task})
            except asyncio.CancelledError:
                self._play_task.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await self._play_task
                raise
            finally:
                self._current = None
            task = self._play_task
            completed = not task.cancelled() and task.exception() is None
            if task.cancelled():
                self.health.count("cut")
            elif task.exception() is not None:
                self.health.count("play_errors")
                log.warning("speech: playing %s failed: %s", item.label, task.exception())
            self._on_finished(item, completed)
