"""What guidance says, and when the person will have heard it.

Every prompt takes time to say, and the speaker plays one phrase at a time (queue rules in
``drivers/speech/queue.py``). Guidance is given the speaker's timing -- in the daemon the
navigator's mirror of the speaker (:class:`uwbnav.drivers.speech.channel.SpeechChannel`), fed
with every Say that leaves it -- and asks it, for each prompt, *when it will have been heard*:
a person can act on an instruction only once it is said. Without a mirror (unit tests, tools)
an estimate from the text length stands in.

:class:`Voice` makes the guide's :class:`~uwbnav.records.Say` records (text from the catalog,
priority by command) and remembers what was said when.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from uwbnav.guidance.catalog import Catalog
from uwbnav.guidance.deviation import COMMANDS
from uwbnav.records import Priority, Say

#: the chime that ends a turn: played as this earcon, meaning "walk on this way"
CHIME_TONE = "confirm"
#: the earcon that says "you are there": played at once, the words follow
ARRIVAL_TONE = "arrived"
#: "Stop." for danger is the alert earcon: three fast high beeps, 0.3 s, where the words would
#: take 1.1 s (at 1 m/s, 0.8 m of walking saved)
STOP_TONE = "alert"

# Says whose command is not listed here are INFO.
PRIORITIES: dict[str, Priority] = {
    "stop": Priority.SAFETY,
    "position_lost": Priority.SAFETY,
    "heading_lost": Priority.SAFETY,
    "arrived": Priority.ARRIVAL,
    **{c: Priority.TURN for c in COMMANDS},
    "stop_turning": Priority.TURN,
}


class SpeechTiming(Protocol):
    """When a phrase pushed now will have been heard; how long one takes (the speaker's mirror)."""

    def heard_at(self, say: Say) -> float: ...

    def length_s(self, say: Say) -> float: ...


class EstimatedTiming:
    """Timing without a speaker mirror: ~14 characters a second plus a lead-in; a chime 0.2 s.

    Close to espeak-ng at 160 wpm for the short prompts (it does not know the queue).
    """

    def heard_at(self, say: Say) -> float:
        return say.t + self.length_s(say)

    def length_s(self, say: Say) -> float:
        if say.tone is not None:
            return 0.2
        return 0.35 + len(say.text) / 14.0


class Voice:
    """The guide's mouth: builds Says from the catalog and knows when they are heard."""

    def __init__(self, catalog: Catalog, lang: str, timing: SpeechTiming | None = None) -> None:
        self.catalog = catalog
        self.lang = lang
        self.timing: SpeechTiming = timing if timing is not None else EstimatedTiming()
        self.last_said: Say | None = None
        self.said_t: dict[str, float] = {}  # command -> when it was last said

    def say(
        self,
        t: float,
        key: str,
        out: list[Any],
        *,
        command: str | None = None,
        tone: str | None = None,
        priority: Priority | None = None,
        **fields: Any,
    ) -> Say:
        """Say catalog message ``key`` (as ``command``, default the key) at ``t``; appended to ``out``.

        ``tone``: play this earcon instead of the words (the text stays, for logs).
        """
        cmd = command or key
        s = Say(
            t=t,
            command=cmd,
            text=self.catalog.text(key, self.lang, **fields),
            priority=priority if priority is not None else PRIORITIES.get(cmd, Priority.INFO),
            tone=tone,
        )
        return self._emit(s, out)

    def chime(self, t: float, out: list[Any], *, walking: bool) -> Say:
        """The chime that ends a turn, a short tone (NavCog ends turns so): "this way".

        To someone turning as they walk it means walk on this way (``go_straight``); to someone
        turning on the spot, stop turning here and wait (``stop_turning``) -- the walk off is said
        in words once the heading is checked.
        """
        key = "go_straight" if walking else "stop_turning"
        s = Say(
            t=t,
            command=key,
            text=self.catalog.text("straight_on" if walking else "stop_turning", self.lang),
            priority=Priority.TURN,
            tone=CHIME_TONE,
        )
        return self._emit(s, out)

    def _emit(self, s: Say, out: list[Any]) -> Say:
        out.append(s)
        self.last_said = s
        self.said_t[s.command] = s.t
        return s

    def heard_at(self, say: Say) -> float:
        """When ``say`` (pushed at ``say.t``) will have been heard, if nothing cuts it."""
        return self.timing.heard_at(say)

    def length_s(
        self, key: str, *, command: str | None = None, tone: str | None = None, **fields: Any
    ) -> float:
        """Airtime of a message as played (for timing a prompt before saying it)."""
        cmd = command or key
        text = self.catalog.text(key, self.lang, **fields)
        return self.timing.length_s(Say(0.0, cmd, text, PRIORITIES.get(cmd, Priority.INFO), tone))

    def heard_in_s(
        self, t: float, key: str, *, command: str | None = None, tone: str | None = None, **fields: Any
    ) -> float:
        """Seconds from ``t`` until message ``key`` pushed at ``t`` is heard, after what plays first.

        Unlike :meth:`length_s` this counts the phrase the speaker is still playing, unless the
        message's priority cuts it.
        """
        cmd = command or key
        text = self.catalog.text(key, self.lang, **fields)
        say = Say(t, cmd, text, PRIORITIES.get(cmd, Priority.INFO), tone)
        return self.timing.heard_at(say) - t

    def chime_length_s(self) -> float:
        """Airtime of the chime."""
        return self.timing.length_s(Say(0.0, "stop_turning", "", Priority.TURN, CHIME_TONE))

    def chime_heard_in_s(self, t: float) -> float:
        """Seconds from ``t`` until a chime pushed at ``t`` is heard (after what plays before it)."""
        return self.timing.heard_at(Say(t, "stop_turning", "", Priority.TURN, CHIME_TONE)) - t

    def since(self, command: str, t: float) -> float:
        """Seconds since ``command`` was last said (``inf`` if never)."""
        s = self.said_t.get(command)
        return math.inf if s is None else t - s


def clock_of(deviation_deg: float) -> int:
    """The clock-face hour of a direction relative to the body: 12 ahead, 3 right, 9 left, 6 behind."""
    return round(deviation_deg / 30.0) % 12 or 12
