"""The speaker on a clock of its own: the same queue rules, and each phrase takes its airtime.

A :class:`SpeechChannel` is what the speaker does, replayed on any clock (the simulator's, or
the navigator's record times): utterances go through the same
:class:`~uwbnav.drivers.speech.queue.UtteranceQueue` as the real
:class:`~uwbnav.drivers.speech.speaker.Speaker` (priority order, a newer turn replaces a queued
one, SAFETY cuts what is playing, arrival drops queued turns), one at a time, each taking

    player latency + [pre-tone + player latency] + the phrase's airtime

(:mod:`uwbnav.drivers.speech.durations`). A phrase is *heard* when it ends; one cut before
:data:`HEARD_SHARE` of it was said is not understood and is not heard at all.

Two users: the simulator, where the channel is the person's ears (nothing reaches the simulated
person any other way), and the navigator, which keeps a mirror of what the speaker is doing so
that guidance knows when each of its prompts will have been heard.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from uwbnav.drivers.speech.durations import PLAYER_LATENCY_S, tone_duration_s
from uwbnav.drivers.speech.queue import DEFAULT_MAX_LEN, PushResult, Utterance, UtteranceQueue, cuts_playing
from uwbnav.drivers.speech.speaker import PRIORITY_TONE
from uwbnav.records import Priority, Say

#: a phrase cut after this share of its words was said is still understood
HEARD_SHARE = 0.85


@dataclass(frozen=True, slots=True)
class Played:
    """One utterance that left the speaker: when it ran and whether the listener got it.

    ``say`` is ``None`` for a bare tone. ``heard`` is False when it was cut too early.
    """

    say: Say | None
    tone: str | None
    t_start: float
    t_end: float
    heard: bool
    cut: bool

    @property
    def heard_say(self) -> Say | None:
        """The instruction as the listener received it (its ``t`` = when it ended), if heard."""
        if self.say is None or not self.heard:
            return None
        return replace(self.say, t=self.t_end)


@dataclass(slots=True)
class _Playing:
    item: Utterance
    t_start: float
    t_speech: float  # the words start here (after the pre-tone)
    t_end: float


class SpeechChannel:
    """A clock-free speaker: :meth:`push` at the phrase's time, :meth:`advance` to let time pass.

    :param airtime_s: ``text -> seconds`` to say a phrase (a
        :class:`~uwbnav.drivers.speech.durations.PhraseDurations`'s ``duration_s``).
    :param lang: language the phrases are in (kept on the utterances, as the speaker does).
    :param pre_tone: a notification tone before each spoken phrase (the ``speech.chime`` option).
    """

    def __init__(
        self,
        airtime_s: Callable[[str], float],
        lang: str = "en",
        *,
        pre_tone: bool = True,
        max_queue: int = DEFAULT_MAX_LEN,
    ) -> None:
        self.airtime_s = airtime_s
        self.lang = lang
        self.pre_tone = pre_tone
        self._queue = UtteranceQueue(max_queue)
        self._playing: _Playing | None = None
        self._ready_t: float | None = None  # when the queue became non-empty while idle
        self._t = -math.inf
        self.log: list[Played] = []
        self.counts: dict[str, int] = {"said": 0, "heard": 0, "cut": 0, "replaced": 0, "dropped": 0}

    # -- inputs ---------------------------------------------------------------------------------
    def push(self, say: Say) -> list[Played]:
        """Queue ``say`` at ``say.t``; returns what finished up to then (including a cut)."""
        done = self.advance(say.t)
        res = self._queue.push_say(say, self.lang, self._current())
        done.extend(self._after_push(say.t, res))
        return done

    def push_tone(self, name: str, t: float) -> list[Played]:
        """Queue a bare tone at ``t``."""
        done = self.advance(t)
        done.extend(self._after_push(t, self._queue.push_tone(name, self._current())))
        return done

    def advance(self, t: float) -> list[Played]:
        """Let time run to ``t``: utterances that end by then are played out, the next ones start."""
        out: list[Played] = []
        while True:
            p = self._playing
            if p is not None:
                if p.t_end > t:
                    break
                out.append(self._finish(p, p.t_end, cut=False))
                self._playing = None
                self._start_next(p.t_end)
                continue
            if self._queue and self._ready_t is not None and self._ready_t < t:
                self._start_next(self._ready_t)
                if self._playing is None:
                    break
                continue
            break
        self._t = max(self._t, t)
        return out

    # -- what guidance asks ---------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """Something is playing or queued."""
        return self._playing is not None or bool(self._queue)

    @property
    def playing(self) -> Utterance | None:
        """What is being played now."""
        return self._current()

    def busy_until(self, priority: Priority = Priority.INFO) -> float:
        """When a new utterance of ``priority`` would start: after what plays and what queues before it."""
        t = self._t
        p = self._playing
        cuts = p is not None and cuts_playing(priority, p.item)
        if p is not None and not cuts:
            t = p.t_end
        elif self._ready_t is not None and self._playing is None:
            t = max(t, self._ready_t)
        for u in self._queue.items():
            if u.priority <= priority and not (priority == Priority.TURN and u.priority == Priority.TURN):
                t += self._length_s(u)
        return t

    def heard_at(self, say: Say) -> float:
        """When ``say``, pushed now, will have been heard (its end), if nothing cuts it."""
        start = max(say.t, self.busy_until(Priority(say.priority)))
        item = Utterance(priority=Priority(say.priority), seq=0, say=say, lang=self.lang)
        return start + self._length_s(item)

    def length_s(self, say: Say) -> float:
        """Airtime of one spoken utterance as played (latency and pre-tone included)."""
        return self._length_s(Utterance(priority=Priority(say.priority), seq=0, say=say, lang=self.lang))

    # -- machinery ------------------------------------------------------------------------------
    def _current(self) -> Utterance | None:
        return self._playing.item if self._playing is not None else None

    def _after_push(self, t: float, res: PushResult) -> list[Played]:
        out: list[Played] = []
        self.counts["replaced"] += len(res.replaced)
        self.counts["dropped"] += len(res.dropped)
        if res.preempt and self._playing is not None:
            out.append(self._finish(self._playing, t, cut=True))
            self._playing = None
        if self._playing is None and self._ready_t is None:
            self._ready_t = t
        return out

    def _start_next(self, t: float) -> None:
        item = self._queue.pop()
        if item is None:
            self._ready_t = None
            return
        self._ready_t = t if self._queue else None
        self._playing = _Playing(item, t, t + self._lead_s(item), t + self._length_s(item))
        if item.say is not None:
            self.counts["said"] += 1

    def _lead_s(self, u: Utterance) -> float:
        """From start to the words (or the tone): the player's latency, and the pre-tone if any."""
        lead = PLAYER_LATENCY_S
        if u.say is not None and u.say.tone is None and self.pre_tone:
            lead += tone_duration_s(PRIORITY_TONE[u.priority]) + PLAYER_LATENCY_S
        return lead

    def _length_s(self, u: Utterance) -> float:
        if u.say is None or u.say.tone is not None:
            tone = u.tone if u.say is None else u.say.tone
            return self._lead_s(u) + tone_duration_s(tone or "notify")
        return self._lead_s(u) + max(0.0, float(self.airtime_s(u.say.text)))

    def _finish(self, p: _Playing, t: float, *, cut: bool) -> Played:
        words = max(1e-9, p.t_end - p.t_speech)
        heard = not cut or (t - p.t_speech) / words >= HEARD_SHARE
        if cut:
            self.counts["cut"] += 1
        if heard and p.item.say is not None:
            self.counts["heard"] += 1
        played = Played(p.item.say, p.item.tone, p.t_start, t, heard, cut)
        self.log.append(played)
        if len(self.log) > 10_000:  # a long `run` session: keep the recent past only
            del self.log[:5000]
        return played
