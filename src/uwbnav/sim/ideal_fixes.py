"""Ideal fixes: the walker's true position in place of the positioner's, to measure what positioning costs.

``uwbnav simulate --ideal-fixes [LAG_S]`` runs the same trips with every fix the product's
positioner gives replaced by where the walker really was ``LAG_S`` seconds before it (0 by
default), flagged valid with a 1σ error of :data:`IDEAL_ERROR_M`. The positioner still runs on
every range, so fixes come at its rate and its anchor health, stand/walk detector and status
reports are the product's; only where the guide believes the person is changes. The difference
between a batch and the same batch with ideal fixes is what the fixes' errors cost guidance on
that map; a lag shows how much a late fix costs (a positioner that stays behind a wearer who
sets off).

This is a measuring instrument for developers: the daemon never builds it.
"""

from __future__ import annotations

import bisect
import dataclasses
from collections import deque
from collections.abc import Callable
from typing import Any

from uwbnav.records import Fix, Range

#: The 1σ error an ideal fix reports: a little above zero, as a real fix's never is exactly 0.
IDEAL_ERROR_M = 0.03
#: Longest lag the history keeps positions for (s).
MAX_LAG_S = 5.0


class IdealFixes:
    """A positioner whose fixes are ``where()`` ``lag_s`` ago, wrapping the product's for the rest.

    ``where`` gives the walker's true position now (the simulation calls :meth:`update` with each
    range as it is received, so now is the range's time). Every other attribute is the wrapped
    positioner's.
    """

    def __init__(self, inner: Any, where: Callable[[], tuple[float, float]], lag_s: float = 0.0) -> None:
        if not 0.0 <= lag_s <= MAX_LAG_S:
            raise ValueError(f"ideal-fix lag must be within 0 … {MAX_LAG_S:g} s, got {lag_s!r}")
        self._inner = inner
        self._where = where
        self.lag_s = lag_s
        self._ts: deque[float] = deque()
        self._xy: deque[tuple[float, float]] = deque()

    def update(self, rng: Range) -> Fix | None:
        """The wrapped positioner's fix for ``rng``, moved to where the walker was ``lag_s`` before it."""
        if not self._ts or rng.t >= self._ts[-1]:
            self._ts.append(rng.t)
            self._xy.append(self._where())
        while len(self._ts) > 1 and self._ts[1] <= rng.t - self.lag_s - 1.0:
            self._ts.popleft()
            self._xy.popleft()
        return self._ideal(self._inner.update(rng))

    def coast(self, t: float) -> Fix | None:
        """The wrapped positioner's coasting fix at ``t``, moved like :meth:`update`'s.

        The walker is not recorded here (no range came): the newest position recorded is used.
        """
        return self._ideal(self._inner.coast(t))

    def _ideal(self, fix: Fix | None) -> Fix | None:
        """``fix`` moved to where the walker was ``lag_s`` before it, valid, with the ideal 1σ."""
        if fix is None:
            return None
        x, y = self._at(fix.t - self.lag_s)
        return dataclasses.replace(fix, x_m=x, y_m=y, error_m=IDEAL_ERROR_M, valid=True, note="ideal fix")

    def _at(self, t: float) -> tuple[float, float]:
        """The walker's position at ``t`` (the newest one recorded at or before it; the oldest if none)."""
        i = bisect.bisect_right(self._ts, t) - 1
        return self._xy[max(i, 0)]

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)
