"""Where a standing user stands: the mean of the fixes since they stopped.

A single fix scatters ~5–10 cm around the truth (more next to furniture that blocks an anchor).
Guidance decides the most safety-relevant thing, the heading a standing user is sent off along,
from where they stand; next to a table a 10 cm error decides between "clear" and "into the
corner", and from one fix to the next it flips the clear way between two directions (a
rotate-left / rotate-right loop). Someone standing does not move, so the fixes since they stopped
average to a steadier point.

The mean restarts when a fix lands further than ``jump_m`` from it (the user did walk after all,
or the positioner moved to a new solution) and only the last ``window_s`` of fixes count, so a
slow drift of the positioner is followed.
"""

from __future__ import annotations

import math
from collections import deque


class StandPoint:
    """Running mean of the fixes of a user who stands still."""

    def __init__(self, *, jump_m: float = 0.3, window_s: float = 3.0) -> None:
        self.jump_m = jump_m
        self.window_s = window_s
        self._fixes: deque[tuple[float, float, float]] = deque()
        self._sx = 0.0
        self._sy = 0.0

    def reset(self) -> None:
        """The user is walking: forget the standing fixes."""
        self._fixes.clear()
        self._sx = self._sy = 0.0

    def add(self, t: float, x_m: float, y_m: float) -> None:
        """A valid fix taken while the user stands."""
        mean = self.xy
        if mean is not None and math.hypot(x_m - mean[0], y_m - mean[1]) > self.jump_m:
            self.reset()
        self._fixes.append((t, x_m, y_m))
        self._sx += x_m
        self._sy += y_m
        while self._fixes and t - self._fixes[0][0] > self.window_s:
            _, ox, oy = self._fixes.popleft()
            self._sx -= ox
            self._sy -= oy

    @property
    def count(self) -> int:
        """Fixes in the mean."""
        return len(self._fixes)

    @property
    def span_s(self) -> float:
        """Seconds between the first and the last fix in the mean (0 with fewer than two)."""
        return self._fixes[-1][0] - self._fixes[0][0] if len(self._fixes) > 1 else 0.0

    @property
    def xy(self) -> tuple[float, float] | None:
        """The mean position, or ``None`` with no standing fix yet."""
        n = len(self._fixes)
        return (self._sx / n, self._sy / n) if n else None
