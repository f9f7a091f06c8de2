"""The real UartRangeSource reading wire bytes through a real pseudo-terminal (os.openpty)."""

import asyncio
import contextlib
import fcntl
import logging
import os
import tty

import pytest
from test_uart_formats import tlv_reply

from uwbnav.drivers.uart import UartRangeSource
from uwbnav.errors import ConfigError
from uwbnav.records import Range


@pytest.fixture
def pty_pair():
    master, slave = os.openpty()
    tty.setraw(slave)
    yield master, os.ttyname(slave)
    for fd in (master, slave):
        with contextlib.suppress(OSError):
            os.close(fd)


async def _collect(src, n, timeout=5.0):
    out = []

    async def take():
        async for rec in src:
            out.append(rec)
            if len(out) >= n:
                return

    try:
        await asyncio.wait_for(take(), timeout)
    finally:
        await src.close()
    return out


async def test_arduino_lines_through_a_pty(pty_pair, caplog):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="arduino", anchor_map={"1786": "A1", "0x22e": "A2"}, clock=lambda: 42.0)
    wire = (
        b"nge: 1.00 m\t RX power: -70 dBm\r\n"  # half line after opening
        b"### TAG ###\r\ndevice address: 7D:00:22:EA\r\n\xff\xfe\x00garbage\r\n"
        b"from: 1786\t Range: 2.53 m\t RX power: -78.46 dBm\r\n"
        b"from: BEEF\t Range: 4.00 m\t RX power: -80.00 dBm\r\n"
        b"from: BEEF\t Range: 4.10 m\t RX power: -80.00 dBm\r\n"
        b"from: 22E\t Range: 3.1"
    )

    async def feed():
        await asyncio.sleep(0.2)
        os.write(master, wire)
        await asyncio.sleep(0.1)
        os.write(master, b"0 m\t RX power: -81.00 dBm\r\n")  # the rest of a line split across reads

    with caplog.at_level(logging.WARNING):
        feeder = asyncio.create_task(feed())
        recs = await _collect(src, 2)
        await feeder
    assert recs == [
        Range(t=42.0, anchor="A1", range_m=2.53, rssi_dbm=-78.46),
        Range(t=42.0, anchor="A2", range_m=3.10, rssi_dbm=-81.0),
    ]
    assert src.health.counters["unknown_id"] == 2
    assert src.health.counters["skipped_lines"] >= 4
    assert sum("BEEF" in r.message for r in caplog.records) == 1  # reported once


async def test_lec_stream_through_a_pty(pty_pair):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="dwm1001-shell")

    async def feed():
        await asyncio.sleep(0.2)
        os.write(
            master,
            b"0,5.12,POS,6.95\r\n\x00\xff\xfe@\x01\x01\r\ndwm> lec\r\n"  # half line, TLV junk, echo
            b"DIST,2,AN0,022E,7.94,8.03,0.00,3.44,AN1,9280,0.00,8.03,0.00,5.12,"
            b"POS,6.95,5.37,-1.97,52\r\n"
            b"DIST,2,AN0,022E,7.94,8.03,0.00,3.4DIST,1,AN0,022E,7.94,8.03,0.00,3.40\r\n"  # merged
            b"DIST,1,AN0,022E,7.94,8.03,0.00,3.39\r\nDIST,2,AN0,02\r\n",
        )

    feeder = asyncio.create_task(feed())
    recs = await _collect(src, 3)
    await feeder
    assert [(r.anchor, r.range_m) for r in recs] == [("22E", 3.44), ("9280", 5.12), ("22E", 3.39)]
    assert src.health.counters["skipped_lines"] >= 4


async def test_a_stream_of_garbage_marks_the_source_degraded_until_ranges_come(pty_pair):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="arduino")
    seen = []

    async def feed():
        await asyncio.sleep(0.2)
        os.write(master, b"\x8f\x13\xa0 wrong baud rate\r\n" * 60)
        for _ in range(40):
            await asyncio.sleep(0.05)
            if src.health.state == "degraded":
                break
        seen.append((src.health.state, src.health.detail))
        os.write(master, b"from: 1786\t Range: 2.53 m\t RX power: -78.46 dBm\r\n")

    feeder = asyncio.create_task(feed())
    it = src.records().__aiter__()
    rec = await asyncio.wait_for(it.__anext__(), 5.0)
    state_after = src.health.state
    await feeder
    await src.close()
    assert seen[0][0] == "degraded" and "baud rate (115200)" in seen[0][1]
    assert rec.range_m == 2.53 and state_after == "ok"


async def test_tlv_polling_through_a_pty(pty_pair):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="dwm1001-tlv", anchor_map={"22E": "A1", "9280": "A2"}, poll_s=0.05)
    good = tlv_reply([(0x022E, 3440, 100), (0x9280, 5120, 80)])
    answers = [
        tlv_reply([], err=4),  # busy
        b"\r\ndwm> ",  # the module was left in shell mode: text, never a whole frame
        good[:40],  # a reply cut off mid-frame
        good[:18] + bytes([0x49, 21, 2]) + good[21:41],  # says 2 anchors, holds 1
        good,
    ]
    requests = []

    async def device():
        loop = asyncio.get_running_loop()
        while len(requests) < len(answers):
            data = await loop.run_in_executor(None, os.read, master, 64)
            os.write(master, answers[len(requests)])
            requests.append(data)

    dev = asyncio.create_task(device())
    recs = await _collect(src, 2)
    await asyncio.wait_for(dev, 2.0)
    assert requests[0] == b"\x0c\x00"  # dwm_loc_get, written in one piece
    assert [(r.anchor, r.range_m, r.quality) for r in recs] == [("A1", 3.44, 100.0), ("A2", 5.12, 80.0)]
    assert src.health.counters["tlv_errors"] == 2  # busy, lying count
    assert src.health.counters["tlv_timeouts"] == 2  # shell text, cut frame


async def test_tlv_device_that_never_gives_ranges_marks_the_source_degraded(pty_pair):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="dwm1001-tlv", poll_s=0.01)
    degraded = []

    async def device():
        loop = asyncio.get_running_loop()
        while not degraded:
            await loop.run_in_executor(None, os.read, master, 64)
            if src.health.state == "degraded":
                degraded.append(src.health.detail)
            # "unknown command" until the source has given up on it, then a real reply
            os.write(master, tlv_reply([(0x22E, 1500, 90)]) if degraded else tlv_reply([], err=1))

    dev = asyncio.create_task(device())
    recs = await _collect(src, 1)
    await asyncio.wait_for(dev, 2.0)
    assert degraded and "dwm1001-tlv" in degraded[0] and "uwb.backend" in degraded[0]
    assert src.health.counters["tlv_errors"] >= 10
    assert recs[0].range_m == 1.5 and src.health.state == "closed"


async def test_port_that_disappears_is_reopened_and_ranges_resume(tmp_path):
    """A USB bridge re-enumerating: the by-id symlink vanishes, then points to a new tty."""
    link = tmp_path / "ttyUWB"
    m1, s1 = os.openpty()
    tty.setraw(s1)
    link.symlink_to(os.ttyname(s1))
    src = UartRangeSource(str(link), fmt="arduino", first_backoff_s=0.05)
    got = []
    states = []

    async def take():
        async for rec in src:
            got.append(rec)
            if len(got) == 2:
                return

    task = asyncio.create_task(take())
    await asyncio.sleep(0.2)
    os.write(m1, b"from: 1786\t Range: 1.00 m\t RX power: -70.00 dBm\r\n")
    for _ in range(40):
        await asyncio.sleep(0.05)
        if got:
            break
    os.close(m1)  # cable pulled
    os.close(s1)
    link.unlink()
    for _ in range(40):
        await asyncio.sleep(0.05)
        if src.health.state == "lost" and src.health.counters.get("reconnects", 0) >= 3:
            break
    states.append((src.health.state, src.health.detail))
    m2, s2 = os.openpty()  # plugged back in: a new tty behind the same name
    tty.setraw(s2)
    link.symlink_to(os.ttyname(s2))
    try:
        for _ in range(60):
            await asyncio.sleep(0.05)
            os.write(m2, b"from: 22E\t Range: 2.00 m\t RX power: -71.00 dBm\r\n")
            if task.done():
                break
        await asyncio.wait_for(task, 1.0)
        state_after = src.health.state
    finally:
        await src.close()
        for fd in (m2, s2):
            with contextlib.suppress(OSError):
                os.close(fd)
    assert [(r.anchor, r.range_m) for r in got] == [("1786", 1.0), ("22E", 2.0)]
    assert states[0][0] == "lost" and "retrying in" in states[0][1]
    # Each failed attempt waits longer: the first retries are spaced 0.05, 0.1, 0.2 ... s.
    assert src.health.counters["reconnects"] >= 3
    assert state_after == "ok"


async def test_missing_port_is_lost_with_backoff_not_a_crash(tmp_path):
    src = UartRangeSource(str(tmp_path / "ttyGONE"), fmt="arduino")
    it = src.records().__aiter__()
    task = asyncio.create_task(it.__anext__())
    await asyncio.sleep(0.3)
    assert src.health.state == "lost"
    assert src.health.counters["reconnects"] >= 1
    await src.close()
    with pytest.raises(StopAsyncIteration):
        await asyncio.wait_for(task, 3.0)


def test_unknown_format_is_config_error():
    with pytest.raises(ConfigError, match="dwm1001-tlv"):
        UartRangeSource("loop://", fmt="nmea")


async def test_anchor_requests_reach_the_bridge_through_a_pty(pty_pair):
    """uwb.anchor_select = "map": the documented ``anchors <short>,…`` line goes out on the port."""
    master, path = pty_pair
    now = [0.0]
    src = UartRangeSource(path, fmt="arduino", anchor_map={"1786": "A1", "0x22e": "A2"}, clock=lambda: now[0])
    got = bytearray()
    # Read what the driver writes without blocking the loop.
    fcntl.fcntl(master, fcntl.F_SETFL, fcntl.fcntl(master, fcntl.F_GETFL) | os.O_NONBLOCK)

    async def read_lines(n):
        deadline = asyncio.get_running_loop().time() + 3.0
        while got.count(b"\n") < n and asyncio.get_running_loop().time() < deadline:
            await asyncio.sleep(0.02)
            with contextlib.suppress(BlockingIOError):
                got.extend(os.read(master, 1024))

    async def feed():
        await asyncio.sleep(0.2)
        os.write(master, b"from: 1786\t Range: 2.53 m\t RX power: -78.46 dBm\r\n")
        assert src.request_anchors(["A2", "A1", "A9"])  # A9 has no wire id: left out
        assert not src.request_anchors(["A2", "A1"])  # the same list again: nothing sent
        await read_lines(1)
        now[0] = 0.1
        assert not src.request_anchors(["A1"])  # changed, but within 0.25 s of the last line
        now[0] = 0.5
        assert src.request_anchors(["A1"])
        await read_lines(2)
        os.write(master, b"from: 22E\t Range: 3.10 m\t RX power: -81.00 dBm\r\n")

    task = asyncio.create_task(feed())
    recs = await _collect(src, 2)
    await task
    assert [r.anchor for r in recs] == ["A1", "A2"]
    assert bytes(got) == b"anchors 22E,1786\nanchors 1786\n"
    assert src.health.counters["anchor_requests"] == 2


async def test_dwm1001_source_sends_no_anchor_request(pty_pair):
    """PANS picks its anchors itself: nothing is written, the call says so."""
    _, path = pty_pair
    src = UartRangeSource(path, fmt="dwm1001-shell")
    assert not src.request_anchors(["A1", "A2"])
