"""Replay a range or session log (docs/formats.md) as a live source.

Yields every record of the log in file order with its recorded ``t`` (ranges, headings,
buttons, and any other type the log holds unless ``kinds`` filters), sleeping the recorded gaps
divided by ``speed``; ``speed=None`` replays as fast as possible. Damaged lines are skipped
with a logging warning (a cut-off last line included). What it does not model: device loss,
serial timing jitter, or the daemon's own clock (records keep the log's clock).
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Collection
from pathlib import Path

from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.errors import ConfigError
from uwbnav.logs.reader import LogReport, iter_log
from uwbnav.records import Record

log = logging.getLogger(__name__)

#: Hand control back to the loop this often when replaying as fast as possible.
_YIELD_EVERY = 200


class LogReplaySource(RecordSource):
    """Records of a JSON Lines log, at recorded speed, a speed factor, or unthrottled."""

    backend = "replay"

    def __init__(
        self,
        path: str | Path,
        *,
        speed: float | None = 1.0,
        kinds: Collection[str] | None = None,
        clock: Clock = time.monotonic,
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
    ) -> None:
        super().__init__(clock=clock)
        self._sleep = sleep
        if speed is not None and (not math.isfinite(speed) or speed <= 0):
            raise ConfigError(f"replay speed must be a positive number or None, got {speed!r}")
        self.path = Path(path)
        self.speed = speed
        self.kinds = frozenset(kinds) if kinds is not None else None
        self.report = LogReport(str(self.path))
        self._closed = False

    async def records(self) -> AsyncIterator[Record]:  # type: ignore[override]
        """Yield the log's records; ends at the end of the file (or on :meth:`close`)."""
        self.health.state = "ok"
        self.health.detail = str(self.path)
        # Pace against the start, not record to record: per-sleep overshoot would otherwise add
        # up over an hour-long session and the replay would fall behind the recorded speed.
        start: tuple[float, float] | None = None  # (log t, clock) of the first record
        t_max = -math.inf
        n = 0
        for rec in iter_log(self.path, report=self.report, warn=self._warn):
            if self._closed:
                break
            if self.kinds is not None and type(rec).TYPE not in self.kinds:
                continue
            if self.speed is not None:
                if start is None:
                    start = (rec.t, self.clock())
                elif rec.t > t_max:
                    due = start[1] + (rec.t - start[0]) / self.speed
                    await self._sleep(max(0.0, due - self.clock()))
            elif n % _YIELD_EVERY == 0:
                await self._sleep(0)
            t_max = max(t_max, rec.t)
            n += 1
            self.health.count("records")
            yield rec
        self.health.state = "closed"
        self.health.detail = f"{self.path}: end of log"

    def _warn(self, msg: str) -> None:
        self.health.count("skipped_lines")
        log.warning("replay: %s", msg)

    async def close(self) -> None:
        """Stop at the next record; idempotent."""
        self._closed = True
        await super().close()
