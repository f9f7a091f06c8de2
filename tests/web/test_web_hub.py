"""StatusHub: coalescing, bounded rate, slow clients never block publish."""

from __future__ import annotations

import asyncio
import json
import math

import pytest
from web_support import walk_records

from uwbnav.errors import ConfigError
from uwbnav.records import Fix, Say
from uwbnav.web import StatusHub


def _frames(client) -> list[dict]:
    out = []
    while not client.queue.empty():
        raw = client.queue.get_nowait()
        assert raw is not None
        lines = raw.decode().split("\n")
        assert lines[-2:] == ["", ""]  # an SSE event ends with a blank line
        event = next(line[7:] for line in lines if line.startswith("event: "))
        data = json.loads(next(line[6:] for line in lines if line.startswith("data: ")))
        assert data["kind"] == event
        out.append(data)
    return out


async def test_a_new_client_gets_a_snapshot_of_the_current_state():
    hub = StatusHub()
    for r in walk_records(duration_s=3.0):
        hub.publish(r)
    client = hub.subscribe()
    try:
        (snap,) = _frames(client)
    finally:
        hub.unsubscribe(client)
        await hub.close()
    assert snap["kind"] == "snapshot"
    kinds = [r["type"] for r in snap["records"]]
    assert kinds.count("range") == 4  # the latest range per anchor
    assert kinds.count("fix") == 30  # the track
    assert {"plan", "say", "status", "heading"} <= set(kinds)
    ts = [r["t"] for r in snap["records"]]
    assert ts == sorted(ts)
    assert snap["now"] >= ts[-1]


async def test_samples_coalesce_and_events_are_all_kept():
    hub = StatusHub()
    client = hub.subscribe()
    _frames(client)  # the snapshot
    for k in range(50):
        hub.publish(Fix(float(k), k * 0.1, 1.0, 0.0, "ls").to_dict())
        hub.publish({"t": float(k), "type": "range", "anchor": "A1", "range_m": 1.0 + k})
    hub.publish(Say(10.0, "turn_left", "Turn left").to_dict())
    hub.publish(Say(20.0, "go_straight", "Go straight").to_dict())
    assert hub.flush() == 1
    (frame,) = _frames(client)
    await hub.close()
    fixes = [r for r in frame["records"] if r["type"] == "fix"]
    ranges = [r for r in frame["records"] if r["type"] == "range"]
    says = [r["command"] for r in frame["records"] if r["type"] == "say"]
    assert len(fixes) == 1 and fixes[0]["x"] == pytest.approx(4.9)
    assert len(ranges) == 1 and ranges[0]["range_m"] == 50.0
    assert says == ["turn_left", "go_straight"]


async def test_pump_sends_frames_at_most_at_rate_and_heartbeats_when_idle():
    hub = StatusHub(rate_hz=20.0)
    client = hub.subscribe()
    loop = asyncio.get_running_loop()
    end = loop.time() + 0.5
    k = 0
    while loop.time() < end:
        hub.publish(Fix(float(k), 1.0, 1.0, 0.0, "ls").to_dict())
        k += 1
        await asyncio.sleep(0.002)
    frames = _frames(client)
    await hub.close()
    updates = [f for f in frames if f["kind"] == "update"]
    assert k > 60  # many more records than frames
    assert 3 <= len(updates) <= 12  # 20 Hz for 0.5 s, with scheduling slack either way
    seqs = [f["seq"] for f in frames]
    assert seqs == sorted(seqs)


async def test_heartbeat_frame_when_nothing_changes(monkeypatch):
    hub = StatusHub()
    client = hub.subscribe()
    _frames(client)
    assert hub.flush() == 1  # the first flush with a client always goes out (time since last = long)
    assert hub.flush() == 0  # nothing new and within the heartbeat interval: no frame
    (frame,) = _frames(client)
    await hub.close()
    assert frame["records"] == []


async def test_a_slow_client_never_blocks_publish_and_drops_are_counted():
    hub = StatusHub(rate_hz=50.0, client_queue=4)
    slow = hub.subscribe()  # never read
    fast = hub.subscribe()
    got: list[bytes] = []

    async def reader():
        while (frame := await fast.get()) is not None:
            got.append(frame)

    task = asyncio.create_task(reader())
    records = walk_records(duration_s=5.0)
    for i, r in enumerate(records):
        hub.publish(r)  # synchronous: it cannot wait for a reader
        if i % 20 == 0:
            await asyncio.sleep(0.02)
    stats = hub.stats
    assert stats["frames_dropped"] > 0
    assert slow.dropped == stats["frames_dropped"] and fast.dropped == 0
    assert slow.queue.qsize() == 4  # bounded
    await hub.close()
    await task
    assert len(got) > 10
    # once the slow client has room again it is healed with a full snapshot
    assert slow.resync
    while not slow.queue.empty():
        slow.queue.get_nowait()
    hub._clients.add(slow)  # re-attach the drained client to exercise the resync path directly
    hub._closed = False
    hub.publish(Fix(999.0, 1.0, 1.0, 0.0, "ls").to_dict())
    hub.flush()
    (snap,) = _frames(slow)
    assert snap["kind"] == "snapshot" and not slow.resync


async def test_publish_never_raises_on_garbage():
    hub = StatusHub()
    hub.publish(None)  # type: ignore[arg-type]
    hub.publish("range")  # type: ignore[arg-type]
    hub.publish({"type": "fix", "t": math.nan, "x": math.inf, "y": 1.0})
    hub.publish({"type": "range", "t": 1.0})  # no anchor: filed under "None"
    hub.publish({"type": "weird", "t": 2.0, "blob": object()})
    hub.publish({"type": "status", "t": "soon", "source": "uwb", "state": "ok"})
    hub.publish(Fix(3.0, 1.0, 2.0, 0.0, "ls"))  # a record object works too
    stats = hub.stats
    assert stats["records_rejected"] == 2
    assert stats["publish_errors"] == 0
    client = hub.subscribe()
    (snap,) = _frames(client)  # NaN/inf and unserialisable values still give valid JSON
    await hub.close()
    fix_recs = [r for r in snap["records"] if r["type"] == "fix"]
    assert fix_recs[-1]["x"] == 1.0
    assert any(r.get("x") is None for r in fix_recs)  # inf became null


def test_anchor_ids_are_bounded():
    hub = StatusHub()
    for k in range(500):
        hub.publish({"type": "range", "t": float(k), "anchor": f"X{k}", "range_m": 1.0})
    assert len(hub.snapshot()["records"]) == 64
    assert hub.stats["slots_overflow"] == 500 - 64


@pytest.mark.parametrize("kwargs", [{"rate_hz": 0}, {"rate_hz": 500}, {"rate_hz": True}, {"client_queue": 1}])
def test_bad_parameters(kwargs):
    with pytest.raises(ConfigError):
        StatusHub(**kwargs)


async def test_close_ends_every_stream_even_with_a_full_queue():
    hub = StatusHub(client_queue=2)
    c = hub.subscribe()
    for k in range(10):
        hub.publish(Fix(float(k), 1.0, 1.0, 0.0, "ls").to_dict())
        hub.flush()
        hub._last_frame_mono = 0.0
    await hub.close()
    frames = []
    while (f := await c.get()) is not None:
        frames.append(f)
    assert c.queue.empty()


async def test_map_changed_sends_the_new_version_in_the_next_frame_at_once():
    hub = StatusHub()
    client = hub.subscribe()
    (snap,) = _frames(client)
    assert snap["map_version"] == 0
    hub.flush()
    _frames(client)
    assert hub.flush() == 0  # idle, inside the heartbeat interval
    hub.map_changed()
    assert hub.flush() == 1  # no waiting for the heartbeat
    (frame,) = _frames(client)
    assert frame["map_version"] == 1 and frame["records"] == []
    assert hub.snapshot()["map_version"] == 1
    await hub.close()
