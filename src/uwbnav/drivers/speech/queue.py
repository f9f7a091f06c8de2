"""What to say next: the pure queue rules, independent of how anything is played.

Rules (issue 4, audio wayfinding practice):

* Order by :class:`~uwbnav.records.Priority` (SAFETY < ARRIVAL < TURN < INFO), first come first
  served inside one priority.
* A newer TURN instruction **replaces** every queued TURN instruction: a stale "turn left" is
  never spoken after the user already turned.
* A newer utterance with the same command and priority replaces the queued one (no "position
  lost" twice in a row); a tone already queued is not queued twice.
* A SAFETY utterance **pre-empts** whatever non-safety utterance is playing, and drops the queued
  TURN instructions: they were computed before the situation that made us say "stop".
* An ARRIVAL utterance drops the queued TURN instructions too (a "turn left" after "you have
  arrived" is wrong guidance), but waits for the one playing. It **cuts a spoken notice** that
  is playing, and the notice is not said again: a walker who hears "arrived" two seconds late
  walks on into whatever lies beyond the goal.
* A TURN instruction **cuts a spoken notice** (INFO) that is playing: a direction cue that waits
  for "Going to the window, 6 metres." is two seconds late, and the notice is said again after it.
* The queue is bounded; when full the least urgent, oldest entry goes first.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from uwbnav.records import Priority, Say

#: how urgent a bare tone is
TONE_PRIORITY: dict[str, Priority] = {
    "alert": Priority.SAFETY,
    "arrived": Priority.ARRIVAL,
    "confirm": Priority.TURN,
    "notify": Priority.INFO,
    "ready": Priority.INFO,
}

#: eight is more than a user can take in while walking; anything beyond is backlog, not guidance
DEFAULT_MAX_LEN = 8


@dataclass(frozen=True, slots=True)
class Utterance:
    """One queued thing to play: a spoken :class:`Say` in a language, or a named tone."""

    priority: Priority
    seq: int
    say: Say | None = None
    lang: str = ""
    tone: str | None = None

    @property
    def label(self) -> str:
        return f"tone:{self.tone}" if self.say is None else f"say:{self.say.command}"


@dataclass(slots=True)
class PushResult:
    """What a push did: whether to cut the current utterance, and what left the queue."""

    preempt: bool = False
    replaced: list[Utterance] = field(default_factory=list)
    dropped: list[Utterance] = field(default_factory=list)


def cuts_playing(priority: Priority, current: Utterance) -> bool:
    """A new spoken utterance of ``priority`` cuts ``current`` as it plays (the module's rules).

    One predicate for the queue and for anyone predicting it (the speech channel's timing
    mirror): a prediction that disagrees with the queue times prompts for a speaker that
    behaves otherwise.
    """
    if priority == Priority.SAFETY:
        return current.priority > Priority.SAFETY
    return (
        priority in (Priority.TURN, Priority.ARRIVAL)
        and current.priority == Priority.INFO
        and current.say is not None
    )


class UtteranceQueue:
    """Priority queue with replacement and pre-emption rules (see the module docstring)."""

    def __init__(self, max_len: int = DEFAULT_MAX_LEN) -> None:
        if max_len < 1:
            raise ValueError("max_len must be at least 1")
        self.max_len = max_len
        self._items: list[Utterance] = []
        self._seq = 0

    def __len__(self) -> int:
        return len(self._items)

    def items(self) -> list[Utterance]:
        """The queue in playing order (a copy)."""
        return sorted(self._items, key=lambda u: (u.priority, u.seq))

    def _next_seq(self) -> int:
        self._seq += 1
        return self._seq

    def push_say(self, say: Say, lang: str, current: Utterance | None = None) -> PushResult:
        """Queue a spoken instruction; ``current`` is what is playing now (for pre-emption)."""
        item = Utterance(priority=Priority(say.priority), seq=self._next_seq(), say=say, lang=lang)
        res = PushResult()

        def stale(u: Utterance) -> bool:
            if u.say is None:
                return False
            if item.priority == Priority.TURN and u.priority == Priority.TURN:
                return True
            if item.priority in (Priority.SAFETY, Priority.ARRIVAL) and u.priority == Priority.TURN:
                return True
            return u.priority == item.priority and u.say.command == say.command

        res.replaced = [u for u in self._items if stale(u)]
        self._items = [u for u in self._items if not stale(u)]
        self._add(item, res)
        res.preempt = current is not None and cuts_playing(item.priority, current)
        if (
            res.preempt
            and current is not None
            and item.priority == Priority.TURN
            and current not in self._items
        ):
            # the notice is said again after the cue (once: it goes back with its own place)
            self._items.append(current)
        return res

    def push_tone(self, name: str, current: Utterance | None = None) -> PushResult:
        """Queue a tone (its priority from :data:`TONE_PRIORITY`); a duplicate queued tone is kept once."""
        priority = TONE_PRIORITY.get(name, Priority.INFO)
        res = PushResult()
        if any(u.tone == name for u in self._items):
            return res
        self._add(Utterance(priority=priority, seq=self._next_seq(), tone=name), res)
        res.preempt = (
            priority == Priority.SAFETY and current is not None and current.priority > Priority.SAFETY
        )
        return res

    def _add(self, item: Utterance, res: PushResult) -> None:
        self._items.append(item)
        while len(self._items) > self.max_len:
            worst = max(self._items, key=lambda u: (u.priority, -u.seq))
            self._items.remove(worst)
            res.dropped.append(worst)

    def pop(self) -> Utterance | None:
        """The most urgent, oldest entry, or ``None`` when empty."""
        if not self._items:
            return None
        best = min(self._items, key=lambda u: (u.priority, u.seq))
        self._items.remove(best)
        return best

    def clear(self) -> list[Utterance]:
        """Drop everything; returns what was dropped."""
        dropped, self._items = self._items, []
        return dropped
