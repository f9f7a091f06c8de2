"""The real UartRangeSource reading wire bytes through a real pseudo-terminal (os.openpty)."""

import asyncio
import contextlib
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
            b"dwm> lec\r\nDIST,2,AN0,022E,7.94,8.03,0.00,3.44,AN1,9280,0.00,8.03,0.00,5.12,"
            b"POS,6.95,5.37,-1.97,52\r\nDIST,2,AN0,02\r\n",
        )

    feeder = asyncio.create_task(feed())
    recs = await _collect(src, 2)
    await feeder
    assert [(r.anchor, r.range_m) for r in recs] == [("22E", 3.44), ("9280", 5.12)]


async def test_tlv_polling_through_a_pty(pty_pair):
    master, path = pty_pair
    src = UartRangeSource(path, fmt="dwm1001-tlv", anchor_map={"22E": "A1", "9280": "A2"}, poll_s=0.05)
    reply = tlv_reply([(0x022E, 3440, 100), (0x9280, 5120, 80)])
    requests = []

    async def device():
        loop = asyncio.get_running_loop()
        while len(requests) < 2:
            data = await loop.run_in_executor(None, os.read, master, 64)
            requests.append(data)
            os.write(master, reply if len(requests) > 1 else tlv_reply([], err=4))  # first: busy

    dev = asyncio.create_task(device())
    recs = await _collect(src, 2)
    await asyncio.wait_for(dev, 2.0)
    assert requests[0] == b"\x0c\x00"
    assert [(r.anchor, r.range_m, r.quality) for r in recs] == [("A1", 3.44, 100.0), ("A2", 5.12, 80.0)]
    assert src.health.counters["tlv_errors"] == 1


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
