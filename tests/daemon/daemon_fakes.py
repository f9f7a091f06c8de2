"""Tiny fakes for the daemon tests: a navigator, sources, a speaker, a catalog.

Also importable by a daemon subprocess as plugin backends (``daemon_fakes:flaky_uwb`` with tests/daemon on PYTHONPATH),
which is how the subprocess tests make a source raise or fall silent mid-run.
"""

from __future__ import annotations

import asyncio
import os
import time

from uwbnav.drivers.base import RecordSource
from uwbnav.records import Heading, Range, Say, Status


class FakeCatalog:
    languages = ("en",)

    def text(self, key, lang, **fields):
        return key.replace("_", " ").capitalize() + "."

    def fixed_phrases(self, lang):
        return {}


class FakeNavigator:
    """Says "go_straight" for every 10th range, "tick_5" on the tick closest after t = 0.5 s."""

    def __init__(self):
        self.catalog = FakeCatalog()
        self.state = "idle"
        self.calls = []
        self._ranges = 0
        self.raise_on_anchor = None

    def feed(self, rec):
        self.calls.append(("feed", rec))
        if isinstance(rec, Range):
            if rec.anchor == self.raise_on_anchor:
                raise RuntimeError("navigator bug")
            self._ranges += 1
            if self._ranges % 10 == 0:
                return [Say(rec.t, "go_straight", "Go straight.")]
        return []

    def tick(self, t):
        self.calls.append(("tick", t))
        return []

    def reload_map(self, t, navmap):
        self.calls.append(("reload_map", t, navmap))
        return [Status(t, "map", "reloaded", "")]

    def snapshot(self):
        return {"state": self.state}


class ListSource(RecordSource):
    """Yields the given records every ``period_s``; then stays open (or ends with ``finite``)."""

    backend = "fake"

    def __init__(self, records, period_s=0.005, *, finite=False, clock=time.monotonic):
        super().__init__(clock=clock)
        self._records = list(records)
        self.period_s = period_s
        self.finite = finite
        self.closed = False

    async def records(self):
        for r in self._records:
            await asyncio.sleep(self.period_s)
            yield r
        if not self.finite:
            await asyncio.Event().wait()

    async def close(self):
        self.closed = True
        await super().close()


class FakeSpeaker:
    def __init__(self):
        self.said = []
        self.tones = []
        self.stopped = False

    async def start(self):
        pass

    def say(self, say):
        self.said.append(say)

    async def tone(self, name):
        self.tones.append(name)

    async def stop(self):
        self.stopped = True

    async def close(self):
        pass


# ---------------------------------------------------------------- plugin backends for subprocesses


class _Ranges(RecordSource):
    """Ranges from 4 anchors at 20 Hz; after ``UWBNAV_TEST_FAULT_AFTER_S`` it misbehaves once.

    ``UWBNAV_TEST_FAULT`` = ``raise`` (an exception, as a yanked USB adapter gives) or ``silent``
    (nothing for 3 s, as a wedged bridge gives). Only the first run of the process misbehaves, so
    the restarted source recovers.
    """

    backend = "test-flaky"
    _faulted = False

    def __init__(self, clock):
        super().__init__(clock=clock)
        self.fault = os.environ.get("UWBNAV_TEST_FAULT", "")
        self.after_s = float(os.environ.get("UWBNAV_TEST_FAULT_AFTER_S", "1.0"))

    async def records(self):
        t0 = self.clock()
        i = 0
        while True:
            await asyncio.sleep(0.05)
            now = self.clock()
            if self.fault and not _Ranges._faulted and now - t0 > self.after_s:
                _Ranges._faulted = True
                if self.fault == "raise":
                    raise OSError(5, "Input/output error (test fault)")
                await asyncio.sleep(3.0)
            i += 1
            yield Range(now, f"A{i % 4 + 1}", 4.0 + 0.01 * (i % 7))


def flaky_uwb(cfg, clock):
    return _Ranges(clock)


class _Headings(RecordSource):
    backend = "test-headings"

    async def records(self):
        while True:
            await asyncio.sleep(0.05)
            yield Heading(self.clock(), 90.0, (3, 3, 3, 3))


def steady_imu(cfg, clock):
    return _Headings(clock=clock)
