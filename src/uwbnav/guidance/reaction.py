"""Learning the user: their reaction delay and walking speed, from what guidance already sees.

Reaction time is largely a trait of the person (within-person spread ~10–20 %, between people
0.5–1.5 s), so guidance measures it online instead of assuming the population mean. After each
turn prompt (``turn``, ``slight``, ``rotate``) said while the user is not already turning, the
heading is watched: the first moment it has moved ``onset_deg`` the prompted way, minus the time a
turn at ``nominal_turn_dps`` needs for those degrees, is when the user started acting on it. The
delay estimate is the median of the last ``window`` such samples together with ``prior_weight``
copies of the prior (the population mean), so one odd sample (a head glance, a prompt the user
missed) moves it little and the first few prompts cannot swing it far.

The rotation rate on the spot is the median of the peak rates of the user's last turns on the
spot (people turn at a steady rate of their own): it times the "stop" that ends such a turn.

The walking speed is a high quantile of the recent measured speeds while walking (above
``walking_mps``): a user slowed down by a turn or stopping is still expected to set off at it.
"""

from __future__ import annotations

import math
from collections import deque
from statistics import median

from uwbnav.frames import wrap180

_MIN_SPEED_SAMPLES = 20  # two seconds of walking before the prior speed is replaced: a short
# first walk is all setting off and stopping, and reads a fast walker as a slow one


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
        prior_rotate_dps: float = 60.0,
        walking_mps: float = 0.3,
        speed_window: int = 150,
        speed_quantile: float = 0.8,
    ) -> None:
        self.prior_s = prior_s
        self.window = window
        self.prior_weight = prior_weight
        self.onset_deg = onset_deg
        self.nominal_turn_dps = nominal_turn_dps
        self.min_s = min_s
        self.max_s = max_s
        self.walking_mps = walking_mps
        self.speed_quantile = speed_quantile
        self._speeds: deque[float] = deque(maxlen=max(1, speed_window))
        self.samples: deque[float] = deque(maxlen=max(1, window))
        self.prior_speed_mps = prior_speed_mps
        self.speed_mps = prior_speed_mps
        self.prior_rotate_dps = prior_rotate_dps
        self._rotations: deque[float] = deque(maxlen=max(1, window))
        self.rotate_dps = prior_rotate_dps
        self._pending: tuple[float, int, float] | None = None  # (t heard, direction, heading then)
        self.delay_s = prior_s
        #: a simple reaction (the chime, "stop") is quicker than a left/right choice; until some are
        #: seen it is taken as this share of the choice delay (simple vs. choice reaction time)
        self.simple_share = 0.8
        self._stops: deque[float] = deque(maxlen=max(1, window))

    def reset(self) -> None:
        """Forget everything learnt (a new user)."""
        self.samples.clear()
        self.delay_s = self.prior_s
        self._rotations.clear()
        self.rotate_dps = self.prior_rotate_dps
        self._speeds.clear()
        self.speed_mps = self.prior_speed_mps
        self._pending = None
        self._stops.clear()

    def prompted(self, t: float, direction: int, heading_deg: float | None, *, turning: bool) -> None:
        """A prompt was heard at ``t``; ``direction`` +1 right, −1 left, 0 for none (go straight, stop).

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
        # the prior only steadies the first samples; from three on they speak for themselves
        prior = [self.prior_s] * (self.prior_weight if len(self.samples) < 3 else 0)
        self.delay_s = median([*self.samples, *prior])
        return delay

    @property
    def simple_share_now(self) -> float:
        """A simple reaction's delay over a choice reaction's, for this user (learnt, else the prior)."""
        if not self._stops:
            return self.simple_share
        return median([*self._stops, self.simple_share])

    @property
    def simple_delay_s(self) -> float:
        """The delay of a simple reaction (stop turning at the chime, stop at the alert)."""
        return self.simple_share_now * self.delay_s

    def on_simple_reaction(self, delay_s: float, choice_s: float) -> None:
        """A measured simple reaction (a chime heard to the turn stopping) after a choice one of ``choice_s``."""
        if math.isfinite(delay_s) and 0.15 <= delay_s <= self.max_s and choice_s >= self.min_s:
            self._stops.append(min(1.5, max(0.3, delay_s / choice_s)))

    def on_rotation(self, peak_dps: float) -> None:
        """The peak rate (deg/s) of a turn on the spot the user just made."""
        if not math.isfinite(peak_dps) or not 20.0 <= peak_dps <= 360.0:
            return  # not a turn on the spot (or a spin no one makes): no sample
        self._rotations.append(peak_dps)
        self.rotate_dps = median([*self._rotations, self.prior_rotate_dps])

    @property
    def speed_learnt(self) -> bool:
        """True once enough walking was seen for :attr:`speed_mps` to be this user's own."""
        return len(self._speeds) >= _MIN_SPEED_SAMPLES

    def on_speed(self, t: float, speed_mps: float) -> None:
        """A measured walking speed; only walking counts toward the cruising speed.

        The cruising speed is the ``speed_quantile`` of the recent walking samples: slowing in
        turns and setting off pull a mean down, and it is the full pace that matters for how
        far someone gets before a prompt lands.
        """
        if not math.isfinite(speed_mps) or speed_mps < self.walking_mps:
            return
        self._speeds.append(min(speed_mps, 2.0))
        if len(self._speeds) >= _MIN_SPEED_SAMPLES:
            ordered = sorted(self._speeds)
            self.speed_mps = ordered[min(len(ordered) - 1, int(self.speed_quantile * len(ordered)))]
