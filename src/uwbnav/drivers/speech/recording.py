"""A speaker that plays nothing and remembers everything: the fake for tests and the simulator.

It runs the same queue and pre-emption machinery as the real speakers; only "playing" differs.
By default an utterance takes no time. ``seconds_per_char`` makes phrases last (simulated
speech at ~15 characters per second is realistic), and ``manual=True`` makes every utterance
last until the test calls :meth:`RecordingSpeaker.release`, so queue behaviour can be tested
without depending on wall-clock time.
"""

from __future__ import annotations

import asyncio

from uwbnav.drivers.speech.queue import DEFAULT_MAX_LEN, Utterance
from uwbnav.drivers.speech.speaker import Speaker
from uwbnav.records import Say


class RecordingSpeaker(Speaker):
    """Records what was played, in order, after the queue rules.

    * :attr:`spoken`: ``(Say, lang)`` of every phrase that started playing (a cut one included);
    * :attr:`interrupted`: the phrases among them that were cut short;
    * :attr:`tones`: every tone played (pre-tones included when ``pre_tone`` is on);
    * :attr:`events`: the whole timeline as ``("say", command, lang)`` / ``("tone", name)`` /
      ``("cut", label)``.
    """

    kind = "recording"

    def __init__(
        self,
        *,
        pre_tone: bool = False,
        manual: bool = False,
        seconds_per_char: float = 0.0,
        max_queue: int = DEFAULT_MAX_LEN,
        tones_only: bool = False,
    ) -> None:
        super().__init__(pre_tone=pre_tone, max_queue=max_queue)
        self.manual = manual
        self.seconds_per_char = seconds_per_char
        self.spoken: list[tuple[Say, str]] = []
        self.interrupted: list[tuple[Say, str]] = []
        self.tones: list[str] = []
        self.events: list[tuple[str, ...]] = []
        self.prerendered: list[tuple[str, str, str]] = []
        self._tones_only = tones_only
        self._gate = asyncio.Event() if manual else None

    async def _prepare(self) -> None:
        self.prerendered = list(self._phrases)
        if self._tones_only:
            self._speech_ok = False
            self.health.state = "tones-only"
            self.health.detail = "recording speaker told to act as if TTS failed"

    async def _hold(self, seconds: float) -> None:
        if self._gate is not None:
            await self._gate.wait()
            self._gate.clear()
        elif seconds > 0:
            await asyncio.sleep(seconds)

    async def _play_tone(self, name: str) -> None:
        self.tones.append(name)
        self.events.append(("tone", name))
        if self._current is not None and self._current.tone is not None:
            await self._hold(0.0)

    async def _play_say(self, say: Say, lang: str) -> None:
        self.spoken.append((say, lang))
        self.events.append(("say", say.command, lang))
        await self._hold(self.seconds_per_char * len(say.text))

    def _on_finished(self, item: Utterance, completed: bool) -> None:
        if not completed:
            self.events.append(("cut", item.label))
            if item.say is not None and self.spoken and self.spoken[-1][0] is item.say:
                self.interrupted.append(self.spoken[-1])

    def release(self) -> None:
        """Manual mode: let the utterance now playing finish."""
        if self._gate is not None:
            self._gate.set()

    async def wait_playing(self, label: str | None = None, timeout_s: float = 2.0) -> Utterance:
        """Wait until something (with this ``label``, e.g. ``"say:turn_left"``) is playing."""

        async def poll() -> Utterance:
            while True:
                cur = self._current
                if cur is not None and (label is None or cur.label == label):
                    return cur
                await asyncio.sleep(0.001)

        return await asyncio.wait_for(poll(), timeout_s)

    @property
    def commands(self) -> list[str]:
        """The commands spoken, in order (a convenience for assertions)."""
        return [s.command for s, _ in self.spoken]
