"""The App with fake parts: logging order, speech, supervision, silence, signals, watchdog."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket

import pytest
from daemon_fakes import FakeNavigator, FakeSpeaker, ListSource

from uwbnav.daemon.app import App, SourceSpec
from uwbnav.daemon.notify import Notifier
from uwbnav.daemon.supervisor import Supervisor
from uwbnav.logs.recorder import SessionRecorder
from uwbnav.records import Range


class Clock:
    def __init__(self):
        self.t = 0.0
        self._loop = asyncio.get_running_loop()
        self._t0 = self._loop.time()

    def __call__(self):
        return self._loop.time() - self._t0


def _lines(rec):
    out = []
    for p in rec.paths:
        out += [json.loads(x) for x in p.read_text().splitlines()]
    return out


async def _until(cond, timeout_s=3.0):
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while not cond():
        if loop.time() > end:
            raise AssertionError("condition not reached")
        await asyncio.sleep(0.01)


def _app(tmp_path, specs, nav=None, **kw):
    nav = nav or FakeNavigator()
    speaker = FakeSpeaker()
    rec = SessionRecorder(tmp_path / "logs")
    sup = Supervisor(backoff_initial_s=0.01, backoff_max_s=0.05)
    app = App(
        nav, specs, speaker, rec, clock=kw.pop("clock", None) or Clock(), supervisor=sup, tick_hz=50, **kw
    )
    return app, nav, speaker, rec


async def test_records_are_logged_fed_and_spoken_in_order(tmp_path):
    ranges = [Range(0.0, f"A{i % 4}", 2.0) for i in range(20)]
    spec = SourceSpec("uwb", lambda: ListSource(ranges), stale_after_s=None)
    app, nav, speaker, rec = _app(tmp_path, [spec])
    task = asyncio.create_task(app.run())
    await _until(lambda: len(speaker.said) >= 3)  # ready + two go_straight
    app.request_stop("test")
    assert await task == 0
    assert speaker.tones == ["ready"]
    assert [s.command for s in speaker.said] == ["ready", "go_straight", "go_straight"]
    assert speaker.stopped
    lines = _lines(rec)
    kinds = [d["type"] for d in lines]
    assert kinds[0] == "session" and kinds[-1] == "status"  # header ... "daemon stopped"
    assert "ready" in kinds and "tick" in kinds
    ts = [d["t"] for d in lines[1:]]
    assert ts == sorted(ts)  # the Navigator sees non-decreasing time
    # every say is logged right after the record that caused it
    for i, d in enumerate(lines):
        if d["type"] == "say" and d["command"] == "go_straight":
            assert lines[i - 1]["type"] == "range"
    feeds = [c for c in nav.calls if c[0] == "feed"]
    assert len(feeds) == 20


async def test_restamped_source_gets_the_app_clock(tmp_path):
    ranges = [Range(1000.0 + i, "A1", 2.0) for i in range(3)]
    spec = SourceSpec("uwb", lambda: ListSource(ranges), stale_after_s=None, restamp=True)
    app, nav, _speaker, _rec = _app(tmp_path, [spec])
    task = asyncio.create_task(app.run())
    await _until(lambda: len([c for c in nav.calls if c[0] == "feed"]) == 3)
    app.request_stop()
    await task
    assert all(c[1].t < 100 for c in nav.calls if c[0] == "feed")


async def test_a_source_that_raises_is_restarted(tmp_path):
    made = []

    class Boom(ListSource):
        async def records(self):
            await asyncio.sleep(0.01)
            yield Range(0.0, "A1", 2.0)
            raise OSError(5, "Input/output error")

    def make():
        made.append(1)
        return Boom([]) if len(made) == 1 else ListSource([Range(0.0, "A2", 2.0)])

    app, nav, _speaker, rec = _app(tmp_path, [SourceSpec("uwb", make, stale_after_s=None)])
    task = asyncio.create_task(app.run())
    await _until(lambda: any(c[0] == "feed" and c[1].anchor == "A2" for c in nav.calls))
    app.request_stop()
    await task
    assert len(made) == 2
    errs = [d for d in _lines(rec) if d["type"] == "source" and d["state"] == "error"]
    assert errs and "Input/output error" in errs[0]["detail"]


async def test_a_silent_source_is_announced_once_reopened_and_recovered(tmp_path):
    made = []

    def make():
        made.append(1)
        if len(made) == 1:
            return ListSource([Range(0.0, "A1", 2.0)])  # one record, then silence
        return ListSource([Range(0.0, "A1", 2.0)] * 5, period_s=0.01)

    app, _nav, speaker, rec = _app(tmp_path, [SourceSpec("uwb", make, stale_after_s=0.2)])
    task = asyncio.create_task(app.run())
    await _until(lambda: any(s.command == "position_back" for s in speaker.said))
    app.request_stop()
    await task
    assert [s.command for s in speaker.said].count("position_lost") == 1
    src = [(d["state"], d.get("was")) for d in _lines(rec) if d["type"] == "source"]
    assert src[:2] == [("lost", None), ("ok", "lost")]
    assert len(made) >= 2


async def test_no_device_announcement_while_guidance_runs(tmp_path):
    nav = FakeNavigator()
    nav.state = "navigating"  # the guide says "position lost" itself
    spec = SourceSpec("uwb", lambda: ListSource([]), stale_after_s=0.1)
    app, _nav, speaker, rec = _app(tmp_path, [spec], nav=nav)
    task = asyncio.create_task(app.run())
    await _until(lambda: any(d["type"] == "source" for d in _lines(rec)))
    app.request_stop()
    await task
    assert [s.command for s in speaker.said] == ["ready"]


async def test_a_navigator_exception_drops_one_record_not_the_daemon(tmp_path, caplog):
    nav = FakeNavigator()
    nav.raise_on_anchor = "BAD"
    recs = [Range(0.0, "BAD", 1.0)] + [Range(0.0, "A1", 1.0)] * 10
    app, _nav, speaker, _rec = _app(
        tmp_path, [SourceSpec("uwb", lambda: ListSource(recs), stale_after_s=None)], nav=nav
    )
    task = asyncio.create_task(app.run())
    await _until(lambda: any(s.command == "go_straight" for s in speaker.said))
    app.request_stop()
    await task
    assert app.errors == 1
    assert "navigator bug" in caplog.text


async def test_ready_and_watchdog_over_notify_socket(tmp_path):
    path = tmp_path / "n.sock"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(str(path))
    s.setblocking(False)
    notifier = Notifier(env={"NOTIFY_SOCKET": str(path), "WATCHDOG_USEC": "100000"})
    app, _nav, _speaker, _rec = _app(tmp_path, [], notifier=notifier)
    task = asyncio.create_task(app.run())
    got: list[bytes] = []

    def drain():
        while True:
            try:
                got.append(s.recv(256))
            except BlockingIOError:
                return

    await _until(lambda: drain() or got.count(b"WATCHDOG=1") >= 3)
    app.request_stop()
    await task
    drain()
    s.close()
    assert got[0].startswith(b"READY=1")
    assert got[-1] == b"STOPPING=1"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
async def test_a_stop_signal_ends_the_run_with_speech_stopped_and_the_log_closed(tmp_path, sig):
    app, _nav, speaker, rec = _app(tmp_path, [SourceSpec("uwb", lambda: ListSource([]), stale_after_s=None)])
    task = asyncio.create_task(app.run())
    await _until(lambda: app.ready)
    os.kill(os.getpid(), sig)
    assert await asyncio.wait_for(task, 3.0) == 0
    assert speaker.stopped
    assert not rec.enabled  # closed (and fsynced first)
    last = _lines(rec)[-1]
    assert last["type"] == "status" and last["detail"] == signal.Signals(sig).name
    # the handlers are removed again: a second signal is no longer the App's business
    loop = asyncio.get_running_loop()
    assert not loop.remove_signal_handler(sig)


async def test_a_stop_during_a_slow_speech_start_does_not_wait_for_it(tmp_path):
    class SlowStart(FakeSpeaker):
        async def start(self):
            await asyncio.sleep(30)  # pre-rendering every phrase on a first boot

    app, _nav, _speaker, rec = _app(tmp_path, [])
    app.speaker = speaker = SlowStart()
    task = asyncio.create_task(app.run())
    await asyncio.sleep(0.05)
    app.request_stop("SIGTERM")
    assert await asyncio.wait_for(task, 5.0) == 0  # not 30 s
    assert not app.ready and speaker.stopped
    assert "ready" not in [d["type"] for d in _lines(rec)]


async def test_a_source_stuck_in_close_does_not_hold_the_stop(tmp_path, caplog):
    class Stuck(ListSource):
        async def close(self):
            await asyncio.sleep(30)  # a driver thread wedged in a read

    specs = [SourceSpec(n, lambda: Stuck([]), stale_after_s=None) for n in ("uwb", "imu", "buttons")]
    app, _nav, speaker, rec = _app(tmp_path, specs, stop_timeout_s=0.3)
    task = asyncio.create_task(app.run())
    await _until(lambda: app.ready)
    app.request_stop("SIGTERM")
    assert await asyncio.wait_for(task, 5.0) == 0
    assert speaker.stopped
    assert _lines(rec)[-1]["detail"] == "SIGTERM"  # the log still got its last line


async def test_the_log_is_fsynced_from_the_loop(tmp_path, monkeypatch):
    import uwbnav.logs.recorder as recorder_mod

    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(recorder_mod.os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    ranges = [Range(0.0, "A1", 2.0)] * 50
    app, _nav, _speaker, rec = _app(
        tmp_path, [SourceSpec("uwb", lambda: ListSource(ranges), stale_after_s=None)]
    )
    rec.fsync_interval_s = 0.02
    task = asyncio.create_task(app.run())
    await _until(lambda: len(synced) >= 3)  # periodic, while running (not only at close)
    assert rec.enabled
    app.request_stop()
    await task


async def test_map_change_reaches_the_navigator_and_a_bad_one_is_logged(tmp_path):
    from uwbnav.daemon.mapwatch import MapChange

    app, nav, _speaker, rec = _app(tmp_path, [])

    class W:
        map_path = tmp_path / "m.yaml"

        async def run(self, cb):
            cb(MapChange("bad", None, "m.yaml: line 3: bad"))
            cb(MapChange("good", {"grid": 1}))
            await asyncio.Event().wait()

    app.map_watcher = W()
    task = asyncio.create_task(app.run())
    await _until(lambda: any(c[0] == "reload_map" for c in nav.calls))
    app.request_stop()
    await task
    maps = [d for d in _lines(rec) if d["type"] == "map"]
    assert [m["state"] for m in maps] == ["rejected", "reloaded"]
    assert maps[0]["reason"] == "m.yaml: line 3: bad"


async def test_moved_anchors_in_a_reloaded_map_ask_for_a_restart(tmp_path, caplog):
    from types import SimpleNamespace

    from uwbnav.daemon.mapwatch import MapChange

    app, nav, _speaker, _rec = _app(tmp_path, [])
    nav.navmap = SimpleNamespace(anchors=[{"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4}])
    moved = SimpleNamespace(anchors=[{"id": "A1", "x": 0.5, "y": 0.0, "z": 2.4}])

    class W:
        map_path = tmp_path / "m.yaml"

        async def run(self, cb):
            cb(MapChange("same", SimpleNamespace(anchors=list(nav.navmap.anchors))))
            cb(MapChange("moved", moved))
            await asyncio.Event().wait()

    app.map_watcher = W()
    task = asyncio.create_task(app.run())
    await _until(lambda: len([c for c in nav.calls if c[0] == "reload_map"]) == 2)
    app.request_stop()
    await task
    warnings = [r for r in caplog.records if "the anchors changed" in r.getMessage()]
    assert len(warnings) == 1  # only for the map whose anchors moved


@pytest.fixture(autouse=True)
async def _no_lingering_tasks():
    """Every App run must clean up after itself (aioesphomeapi's verify_no_lingering_tasks)."""
    yield
    await asyncio.sleep(0)
    me = asyncio.current_task()
    left = [t for t in asyncio.all_tasks() if t is not me and not t.done()]
    for t in left:
        t.cancel()
    assert not left, f"tasks left running: {[t.get_name() for t in left]}"


class _AskingSource(ListSource):
    """A UWB source with the bridge option: remembers every anchor list it was handed."""

    def __init__(self, records):
        super().__init__(records, period_s=0.05)
        self.asked = []

    def request_anchors(self, anchor_ids):
        self.asked.append(tuple(anchor_ids))
        return True


class _Positioner:
    def __init__(self):
        self.calls = 0

    def preferred_anchors(self):
        self.calls += 1
        return ("A1", "A2", "A3", "A4")


@pytest.mark.parametrize("enabled", [True, False])
async def test_the_positioners_anchor_choice_goes_to_the_uwb_source(tmp_path, enabled):
    """uwb.anchor_select = "map": the tick loop hands preferred_anchors() to the source, ≤ 4×/s."""
    src = _AskingSource([Range(0.0, f"A{i % 4}", 2.0) for i in range(200)])
    nav = FakeNavigator()
    nav.positioner = _Positioner()
    spec = SourceSpec("uwb", lambda: src, stale_after_s=None)
    app, nav, _, _ = _app(tmp_path, [spec], nav=nav, request_anchors=enabled)
    task = asyncio.create_task(app.run())
    await _until(lambda: sum(1 for c in nav.calls if c[0] == "tick") >= 40)  # ≥ 0.8 s at 50 Hz
    app.request_stop("test")
    assert await task == 0
    if enabled:
        assert src.asked and set(src.asked) == {("A1", "A2", "A3", "A4")}
        ticks = sum(1 for c in nav.calls if c[0] == "tick")
        assert len(src.asked) <= ticks // 10 + 1  # every 0.25 s, not every 20 ms tick
    else:
        assert src.asked == [] and nav.positioner.calls == 0
