"""A speaker that prints: the demo, ``run`` on simulated hardware, and a Pi without a sound card."""

from __future__ import annotations

from collections.abc import Callable

from uwbnav.drivers.speech.queue import DEFAULT_MAX_LEN
from uwbnav.drivers.speech.speaker import Speaker
from uwbnav.records import Say


class ConsoleSpeaker(Speaker):
    """Prints each utterance as one line: ``say [en] turn_left: Turn left`` / ``tone ready``.

    Printing takes no time, so nothing is ever cut; the queue rules still decide what is printed
    when several instructions arrive in one loop iteration. Pre-tones are off by default (they
    would double every line).
    """

    kind = "console"

    def __init__(
        self,
        *,
        print_fn: Callable[[str], object] = print,
        pre_tone: bool = False,
        max_queue: int = DEFAULT_MAX_LEN,
    ) -> None:
        super().__init__(pre_tone=pre_tone, max_queue=max_queue)
        self.print_fn = print_fn

    async def _play_tone(self, name: str) -> None:
        self.print_fn(f"tone {name}")

    async def _play_say(self, say: Say, lang: str) -> None:
        self.print_fn(f"say [{lang}] {say.command}: {say.text}")
