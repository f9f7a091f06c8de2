"""Learning the user: their reaction delay and walking speed, from what guidance already sees.

Reaction time is largely a trait of the person (within-person spread ~10–20 %, between people
0.5–1.5 s), so guidance measures it online instead of assuming the population mean. After each
turn prompt (``turn``, ``slight``, ``rotate``) said while the user is not already turning, the
heading is watched: the first moment it has moved ``onset_deg`` the prompted way, minus the time a
turn at ``nominal_turn_dps`` needs for those degrees, is when the user started acting on it. The
delay estimate is the median of the last ``window`` such samples together with ``prior_weight``
copies of the prior (the population mean), so one odd sample (a head glance, a prompt the user
missed) moves it little and the first few prompts cannot swing it far.

The walking speed is a slow average of the measured speed while walking (above
``walking_mps``): a user slowed down by a turn or stopping is still expected to set off at it.
"""

from __future__ import annotations

import math
from collections import deque
from statistics import median

from uwbnav.frames import wrap180


class ReactionEstimator:
    """Robust running estimate of one user's reaction delay (s) and cruising speed (m/s)."""

    def __init__(
        self,
        prior_s: float = 1.0,
        *,
        window: int = 9,
        prior_weight: int = 1,
        onset_deg: float = 10.0,
        nominal_turn_dps: float = 50.0,
        min_s: float = 0.4,
        max_s: float = 2.5,
        prior_speed_mps: float = 0.7,
        walking_mps: float = 0.3,
        speed_tau_s: float = 1.5,
    ) -> None:
        self.prior_s = prior_s
        self.window = window
        self.prior_weight = prior_weight
        self.onset_deg = onset_deg
        self.nominal_turn_dps = nominal_turn_dps
        self.min_s = min_s
        self.max_s = max_s
        self.walking_mps = walking_mps
        self.speed_tau_s = speed_tau_s
        self.samples: deque[float] = deque(maxlen=max(1, window))
        self.speed_mps = prior_speed_mps
        self._speed_t: float | None = None
        self._pending: tuple[float, int, float] | None = None  # (t said, direction, heading then)
        self.delay_s = prior_s

    def reset(self) -> None:
        """Forget everything learnt (a new user)."""
        self.samples.clear()
        self.delay_s = self.prior_s
        self._pending = None

    def prompted(self, t: float, direction: int, heading_deg: float | None, *, turning: bool) -> None:
        """A prompt was said at ``t``; ``direction`` +1 right, −1 left, 0 for none (go straight, stop).

        Only a turn prompt said to a user who is not turning already gives a clean sample; any
        other prompt cancels the one being watched (the user may act on the newer one instead).
        """
        if direction == 0 or heading_deg is None or turning or self.window <= 0:
            self._pending = None
            return
        self._pending = (t, direction, heading_deg)

    def on_heading(self, t: float, heading_deg: float) -> float | None:
        """A heading sample; returns the new delay sample if this one completed it."""
        if self._pending is None:
            return None
        t0, sign, h0 = self._pending
        if t - t0 > self.max_s + self.onset_deg / self.nominal_turn_dps:
            self._pending = None  # not carried out (or not noticed): no sample
            return None
        if sign * wrap180(heading_deg - h0) < self.onset_deg:
            return None
        self._pending = None
        delay = t - t0 - self.onset_deg / self.nominal_turn_dps
        if not self.min_s <= delay <= self.max_s:
            return None  # a glance before anyone can react, or a very late one: not a reaction
        self.samples.append(delay)
        self.delay_s = median([*self.samples, *([self.prior_s] * self.prior_weight)])
        return delay

    def on_speed(self, t: float, speed_mps: float) -> None:
        """A measured walking speed; only walking counts toward the cruising speed."""
        if self._speed_t is None or not math.isfinite(speed_mps):
            self._speed_t = t
            return
        dt = t - self._speed_t
        self._speed_t = t
        if speed_mps < self.walking_mps or dt <= 0.0:
            return
        a = 1.0 - math.exp(-min(dt, 1.0) / self.speed_tau_s)
        self.speed_mps += a * (min(speed_mps, 2.0) - self.speed_mps)
