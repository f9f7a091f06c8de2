"""The simulated clock: time only moves when the simulation says so.

Batch trials step it as fast as the CPU allows (:meth:`SimClock.advance`). The live ``sim``
backends of ``uwbnav run`` pace it against the wall clock with a speed factor
(:class:`PacedClock`): at ``speed=1`` one simulated second takes one real second.
"""

from __future__ import annotations

import asyncio
import time


class SimClock:
    """A monotonic simulated time in seconds, starting at ``t0``."""

    def __init__(self, t0: float = 0.0) -> None:
        self._t = float(t0)

    def __call__(self) -> float:
        return self._t

    @property
    def now(self) -> float:
        """The current simulated time."""
        return self._t

    def advance(self, dt: float) -> float:
        """Move time forward by ``dt`` (≥ 0) seconds; returns the new time."""
        if dt < 0:
            raise ValueError(f"the simulated clock cannot run backwards (dt={dt})")
        self._t += dt
        return self._t

    def set(self, t: float) -> None:
        """Jump to ``t`` (not earlier than now)."""
        if t < self._t:
            raise ValueError(f"the simulated clock cannot run backwards ({t} < {self._t})")
        self._t = float(t)


class PacedClock(SimClock):
    """Simulated time that follows the wall clock times ``speed`` (for the live daemon on sim drivers)."""

    def __init__(self, speed: float = 1.0, t0: float = 0.0, *, wall: object = time.monotonic) -> None:
        super().__init__(t0)
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = float(speed)
        self._wall = wall
        self._wall0 = self._wall()  # type: ignore[operator]
        self._t0 = float(t0)

    def wall_target(self) -> float:
        """The simulated time the wall clock says it should be now."""
        return self._t0 + (self._wall() - self._wall0) * self.speed  # type: ignore[operator]

    async def sleep_until(self, t: float) -> None:
        """Sleep (really) until the simulated time ``t`` is due on the wall clock."""
        delay = (t - self.wall_target()) / self.speed
        if delay > 0:
            await asyncio.sleep(delay)
