"""The one interface every record source implements (ranges, headings, buttons).

A source is an async iterator of records plus ``close()``. It never raises for bad data on the
wire: it skips it and counts it in ``stats``. It raises :class:`~uwbnav.errors.DeviceError` only
when the device cannot be used at all and retrying is pointless (wrong chip, permission denied);
a device that disappears is retried with capped backoff while ``health`` says ``"lost"``.

Live sources stamp records with ``clock()`` (``time.monotonic`` by default); replay and
simulated sources carry their own time.
"""

from __future__ import annotations

import abc
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field

from uwbnav.records import Record

Clock = Callable[[], float]


@dataclass
class SourceHealth:
    """What a source can say about itself, for ``check``, the status page and the session log."""

    state: str = "starting"  # "starting" | "ok" | "degraded" | "lost" | "closed"
    detail: str = ""
    counters: dict[str, int] = field(default_factory=dict)

    def count(self, key: str, n: int = 1) -> None:
        """Add ``n`` to a named counter (lines skipped, reconnects, I2C retries, ...)."""
        self.counters[key] = self.counters.get(key, 0) + n


class RecordSource(abc.ABC):
    """Base class of every source. Subclasses implement :meth:`records`."""

    #: backend name as used in config (``uart``, ``bno055``, ``replay``, ``sim``, ...)
    backend: str = "?"

    def __init__(self, *, clock: Clock = time.monotonic) -> None:
        self.clock = clock
        self.health = SourceHealth()

    @abc.abstractmethod
    def records(self) -> AsyncIterator[Record]:
        """Yield records until closed (or, for a replay, until the log ends)."""

    def __aiter__(self) -> AsyncIterator[Record]:
        return self.records()

    async def close(self) -> None:
        """Release the device; idempotent."""
        self.health.state = "closed"
