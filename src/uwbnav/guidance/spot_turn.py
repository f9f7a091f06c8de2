"""A turn on the spot, ended by a timed "stop": how a standing user is pointed somewhere exactly.

A standing person told "turn left" or "slight left" turns by an amount of their own choosing and
sets off at once: open loop, and next to furniture it walks them into it. Told "rotate left"
they turn on the spot and wait. So a standing user is always turned with "rotate …" and the turn
is ended by "stop", said one reaction delay before the heading reaches the target:

* once the turn is seen in the heading (rate toward the target above ``ONSET_DPS``), "stop" is
  due when the degrees left are what the user turns in one reaction delay, at their own rotation
  rate (learnt: a person turns on the spot at a steady rate of their own);
* for a small turn the stop is due before the turn can be seen: the user acts on both prompts
  after about the same delay, so "stop" said ``angle / rate`` after "rotate" ends the turn there.

The user is then standing (``stop`` leaves them waiting for the next prompt), the residual is
measured, and guidance sends them off with "go straight" or turns them again.
"""

from __future__ import annotations

from dataclasses import dataclass

from uwbnav.frames import wrap180
from uwbnav.guidance.deviation import ROTATE_LEFT, ROTATE_RIGHT

#: Turn rates at or below this are heading noise or head sway, not the turn.
ONSET_DPS = 25.0


@dataclass
class SpotTurn:
    """One on-the-spot turn toward ``target_deg``; ``sign`` +1 = clockwise (right), −1 = left."""

    t_said: float
    sign: int
    target_deg: float
    start_deg: float
    seen: bool = False
    peak_dps: float = 0.0

    @property
    def command(self) -> str:
        """The prompt that starts this turn."""
        return ROTATE_RIGHT if self.sign > 0 else ROTATE_LEFT

    def remaining_deg(self, heading_deg: float) -> float:
        """Degrees still to turn the prompted way (negative: past the target)."""
        return self.sign * wrap180(self.target_deg - heading_deg)

    def step(self, t: float, heading_deg: float, rate_dps: float, delay_s: float, rotate_dps: float) -> str:
        """``"wait"``, ``"stop"`` (say it now: the turn ends at the target) or ``"unheard"``.

        ``rate_dps`` is the measured turn rate (> 0 clockwise), ``delay_s`` the user's reaction
        delay and ``rotate_dps`` their usual rotation rate on the spot. ``"unheard"``: no turn
        came long after anyone reacts; there is nothing to stop, the prompt is repeated later.
        """
        toward = rate_dps * self.sign
        if toward > ONSET_DPS:
            self.seen = True
            self.peak_dps = max(self.peak_dps, toward)
        left = self.remaining_deg(heading_deg)
        if self.seen:
            if left <= 0.0:
                return "stop"
            # the smoothed rate lags at the start of the turn: the person's own rate is better
            rate = max(toward, rotate_dps)
            if toward <= ONSET_DPS and t - self.t_said > delay_s + 0.5:
                return "stop"  # stopped turning by themselves: end the prompt, measure, go on
            return "stop" if left <= rate * delay_s else "wait"
        # not seen yet. A turn shorter than one reaction delay needs its "stop" before it can be
        # seen: both prompts are acted on after about the same delay, so "stop" said the turn's
        # own duration after "rotate" ends it at the target.
        need_s = self.sign * wrap180(self.target_deg - self.start_deg) / max(rotate_dps, 1.0)
        if need_s <= delay_s and t - self.t_said >= need_s:
            return "stop"
        return "unheard" if t - self.t_said > delay_s + 2.0 else "wait"

    def turned_deg(self, heading_deg: float) -> float:
        """How far the heading has moved since the prompt (either way)."""
        return abs(wrap180(heading_deg - self.start_deg))
