"""The status page cannot hurt guidance or the log (issue 14): timeouts, caps, slow streams, accept
errors. In-process against a real server on loopback; waits are bounded, nothing asserts timing.
"""

from __future__ import annotations

import asyncio
import errno
import logging
import socket

import pytest

from uwbnav.web import StatusHub, StatusServer
from uwbnav.web import guard as guard_mod
from uwbnav.web import hub as hub_mod

PAYLOAD = {"width_m": 1.0, "height_m": 1.0}


async def _until(cond, timeout_s: float = 10.0) -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while not cond():
        if loop.time() > end:
            raise AssertionError("condition not met in time")
        await asyncio.sleep(0.02)


async def _get(port: int, path: str = "/api/state") -> tuple[int, bytes]:
    r, w = await asyncio.open_connection("127.0.0.1", port)
    w.write(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
    await w.drain()
    data = await asyncio.wait_for(r.read(), 10)
    w.close()
    status = int(data.split(b" ", 2)[1])
    return status, data


async def _half_open(port: int, rcvbuf: int = 0, request: bytes = b"") -> socket.socket:
    """A raw client socket (non-blocking: the server runs in this same loop) that sent ``request``;
    by default the start of a request whose headers never end."""
    loop = asyncio.get_running_loop()
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.setblocking(False)
    await loop.sock_connect(s, ("127.0.0.1", port))
    await loop.sock_sendall(s, request or b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
    return s


def _closed(s: socket.socket) -> bool:
    try:
        return s.recv(4096) == b""
    except BlockingIOError:
        return False
    except OSError:
        return True


@pytest.fixture
async def server():
    srv = StatusServer(
        StatusHub(rate_hz=20.0),
        PAYLOAD,
        port=0,
        max_connections=24,
        max_per_peer=12,
        header_timeout_s=0.5,
        idle_timeout_s=0.5,
    )
    await srv.start()
    try:
        yield srv
    finally:
        await srv.stop()


async def test_half_open_connections_time_out(server):
    socks = [await _half_open(server.port) for _ in range(3)]
    await _until(lambda: all(_closed(s) for s in socks))
    assert server.stats["conn_header_timeouts"] >= 3
    for s in socks:
        s.close()
    status, _ = await _get(server.port)
    assert status == 200


async def test_idle_keep_alive_times_out(server):
    r, w = await asyncio.open_connection("127.0.0.1", server.port)
    w.write(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    await w.drain()
    await asyncio.wait_for(r.readuntil(b"\r\n\r\n"), 10)
    await asyncio.wait_for(r.read(), 10)  # read to EOF: the idle connection is closed by the server
    w.close()
    await _until(lambda: server.stats["conn_idle_timeouts"] >= 1)


async def test_a_flood_of_half_open_connections_never_keeps_a_request_out(server):
    socks = [await _half_open(server.port) for _ in range(100)]
    await _until(lambda: server.stats["conn_accepted"] >= 100)
    assert server.stats["conn_open"] <= 24  # the caps hold, whatever the flood
    status, body = await _get(server.port)  # the newest connection evicts the oldest idle one
    assert status == 200 and b'"mode"' in body
    assert server.stats["conn_evicted"] >= 100 - 24
    for s in socks:
        s.close()


async def test_accept_errors_are_logged_once_per_burst(server, caplog, monkeypatch):
    g = server.guard
    assert g is not None
    real = g.sock
    calls = {"n": 0}

    class Flaky:
        def accept(self):
            calls["n"] += 1
            if calls["n"] <= 500:
                raise OSError(errno.EMFILE, "Too many open files")
            return real.accept()

        def fileno(self):
            return real.fileno()

        def close(self):
            real.close()

    g.sock = Flaky()
    monkeypatch.setattr(guard_mod, "ACCEPT_PAUSE_S", 0.0)
    with caplog.at_level(logging.WARNING, logger="uwbnav.web.guard"):
        for _ in range(500):
            g._on_readable()
        status, _ = await _get(server.port)
    assert status == 200
    msgs = [r.getMessage() for r in caplog.records if r.name == "uwbnav.web.guard"]
    assert len(msgs) == 2, msgs  # one when the burst starts, one when accepting works again
    assert "EMFILE" in msgs[0] and "500 failed accept()" in msgs[1]
    assert "Traceback" not in caplog.text
    assert server.stats["accept_errors"] == 500 and server.stats["accept_error_bursts"] == 1


async def test_a_stream_that_is_never_read_is_dropped_after_a_bounded_backlog(server):
    hub = server.hub
    # a small window: the backlog shows fast (the test's choice; the bound holds for any window)
    s = await _half_open(
        server.port, rcvbuf=4096, request=b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
    )
    await _until(lambda: hub.stats["clients"] == 1)
    big = {"t": 0.0, "type": "status", "source": "x", "state": "ok", "detail": "y" * 3000}
    for i in range(2000):
        hub.publish({**big, "t": float(i), "source": f"s{i % 50}"})
        hub.flush()
        await asyncio.sleep(0)
        if hub.stats["clients_dropped_slow"]:
            break
        await asyncio.sleep(0.005)
    assert hub.stats["clients_dropped_slow"] == 1
    assert hub.stats["clients"] == 0
    s.close()
    # a new browser gets the slot and its snapshot
    r, w = await asyncio.open_connection("127.0.0.1", server.port)
    w.write(b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    await w.drain()
    head = await asyncio.wait_for(r.readuntil(b"event: snapshot"), 10)
    assert b"200" in head.split(b"\r\n", 1)[0]
    w.close()


async def test_backlog_counts_frames_on_the_wire(server):
    assert hub_mod.MAX_BACKLOG_FRAMES >= 10  # a phone that stalls a moment is healed, not cut off
    r, w = await asyncio.open_connection("127.0.0.1", server.port)
    w.write(b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    await w.drain()
    await _until(lambda: server.hub.stats["clients"] == 1)
    await asyncio.wait_for(r.readuntil(b"event: snapshot"), 10)
    client = next(iter(server._stream_clients))
    await _until(lambda: client.backlog() == 0)  # a reading browser has nothing outstanding
    w.close()


async def test_streams_per_peer_are_capped(server, monkeypatch):
    from uwbnav.web import server as server_mod

    monkeypatch.setattr(server_mod, "MAX_STREAMS_PER_PEER", 2)
    writers = []
    for _ in range(2):
        r, w = await asyncio.open_connection("127.0.0.1", server.port)
        w.write(b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        await w.drain()
        await asyncio.wait_for(r.readuntil(b"event: snapshot"), 10)
        writers.append(w)
    status, _ = await _get(server.port, "/api/stream")
    assert status == 503
    for w in writers:
        w.close()


def test_status_page_messages_name_the_config_file_and_key(tmp_path):
    from pathlib import Path

    from uwbnav.daemon.config import config_from_dict
    from uwbnav.daemon.wiring import _status_page
    from uwbnav.errors import ConfigError
    from uwbnav.planning import load_map

    lab = Path(__file__).resolve().parents[2] / "maps" / "lab" / "lab.yaml"
    navmap = load_map(lab)
    doc = {"map": {"path": str(lab)}, "status_page": {"enabled": True, "host": "0.0.0.0"}}
    with pytest.raises(ConfigError, match=r"c\.toml: status_page\.host = '0\.0\.0\.0'"):
        _status_page(config_from_dict(doc, tmp_path / "c.toml"), navmap, None)
    doc["status_page"] |= {"allow_remote": True, "token": "short"}
    with pytest.raises(ConfigError, match=r"c\.toml: status_page\.token must be"):
        _status_page(config_from_dict(doc, tmp_path / "c.toml"), navmap, None)
