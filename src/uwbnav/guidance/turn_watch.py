"""A turn the user was asked for, watched on the heading until the chime ends it.

The turn prompt ("Turn left, to 9 o'clock.") is heard when it has been said; the user starts
turning a reaction delay later, at a rate of their own and by an amount they judge. Nothing is
timed open loop: the heading is watched, and the chime that ends the turn is given when the
heading, carried on at the measured rate for the chime's airtime plus the user's simple
reaction delay, would reach the target (less a small margin: stopping takes a moment). Verdicts:

* ``wait``: nothing to do yet;
* ``chime``: end the turn now;
* ``unheard``: the turn was not begun within ``start_s`` of being heard (not taken in);
* ``wrong_way``: the user is turning the other way (a left/right mix-up), judged only once they
  could have reacted to the prompt (before that, a turn is what they were doing already);
* ``settled``: the user began, then stopped turning short of or past the target without a chime
  being due (their own amount ran out, or an overshoot): look again from where they face.
"""

from __future__ import annotations

from dataclasses import dataclass

from uwbnav.frames import wrap180

#: the heading has moved this far the asked way: the turn has begun
ONSET_DEG = 8.0
#: ... or this far the other way, turning: it is going the wrong way
WRONG_WAY_DEG = 15.0
#: after turning, steady this long: the user has stopped turning
SETTLE_S = 0.3


@dataclass(slots=True)
class TurnWatch:
    """One turn in progress (``sign`` +1 right, −1 left; bearings in degrees)."""

    command: str
    sign: int
    target_deg: float
    start_deg: float
    t_said: float
    t_heard: float
    walking: bool
    started_t: float | None = None
    #: how far round the asked way the target is (degrees, may exceed 180: the long way round)
    total_deg: float = -1.0
    _turned: float = 0.0
    _last_deg: float | None = None

    def __post_init__(self) -> None:
        if self.total_deg < 0.0:
            self.total_deg = (self.sign * (self.target_deg - self.start_deg)) % 360.0

    @property
    def delay_s(self) -> float | None:
        """This prompt's own reaction delay: from heard to the turn's start (``None`` until begun)."""
        return None if self.started_t is None else max(0.0, self.started_t - self.t_heard)

    def _follow(self, heading_deg: float) -> None:
        last = self.start_deg if self._last_deg is None else self._last_deg
        self._turned += self.sign * wrap180(heading_deg - last)
        self._last_deg = heading_deg

    def remaining_deg(self, heading_deg: float) -> float:
        """How much more turning the asked way reaches the target (negative: past it)."""
        self._follow(heading_deg)
        return self.total_deg - self._turned

    def turned_deg(self, heading_deg: float) -> float:
        """How far the user has turned the asked way since the prompt (unwrapped)."""
        self._follow(heading_deg)
        return self._turned

    def step(
        self,
        t: float,
        heading_deg: float,
        rate_dps: float,
        still_s: float,
        *,
        lead_s: float,
        margin_deg: float,
        start_s: float,
        rate_floor_dps: float = 0.0,
        react_s: float = 0.0,
    ) -> str:
        """The verdict for this heading sample (see the module docstring).

        ``lead_s``: how long from now until the user acts on a chime said now; ``rate_floor_dps``:
        the user's known turning rate (the measured one lags the start of a turn); ``react_s``: the
        user's reaction delay (no turn before the prompt was heard plus this is a reply to it).
        """
        turned = self.turned_deg(heading_deg)
        toward = self.sign * rate_dps
        remaining = self.remaining_deg(heading_deg)
        if self.started_t is None:
            if turned >= ONSET_DEG:
                # the heading moved ONSET_DEG: at a person's turning rate that began ~0.1 s ago
                self.started_t = t - ONSET_DEG / max(30.0, rate_floor_dps, toward)
            elif turned <= -WRONG_WAY_DEG and toward < 0 and t >= self.t_heard + react_s:
                return "wrong_way"
            elif t > self.t_heard + start_s:
                return "unheard"
            else:
                return "wait"
        if remaining <= max(0.0, toward, rate_floor_dps) * lead_s + margin_deg:
            return "chime"
        if still_s >= SETTLE_S:
            return "settled"
        return "wait"
