"""StatusServer over real sockets: endpoints, the SSE stream, token and Host checks, limits."""

from __future__ import annotations

import asyncio
import base64
import hashlib
import json
import re
import socket

import aiohttp
import pytest
from web_support import walk_records

from uwbnav.errors import ConfigError
from uwbnav.web import StatusHub, StatusServer
from uwbnav.web.server import is_loopback

TOKEN = "s3cret-token-0123456789"


def _base(server: StatusServer) -> str:
    return f"http://127.0.0.1:{server.port}"


async def _read_events(resp: aiohttp.ClientResponse, n: int, timeout: float = 5.0) -> list[tuple[str, dict]]:
    events: list[tuple[str, dict]] = []
    event = None

    async def run():
        nonlocal event
        async for raw in resp.content:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: "):
                events.append((event or "message", json.loads(line[6:])))
                if len(events) >= n:
                    return

    await asyncio.wait_for(run(), timeout)
    return events


async def test_page_map_and_state(live_server, payload):
    async with aiohttp.ClientSession() as s:
        async with s.get(_base(live_server) + "/") as r:
            assert r.status == 200 and r.content_type == "text/html"
            html = await r.text()
            csp = r.headers["Content-Security-Policy"]
            assert "Server" not in r.headers
            assert r.headers["X-Content-Type-Options"] == "nosniff"
        # the CSP allows exactly the page's own inline script, nothing from elsewhere
        (script,) = re.findall(r"<script>(.*?)</script>", html, re.S)
        digest = base64.b64encode(hashlib.sha256(script.encode()).digest()).decode()
        assert f"'sha256-{digest}'" in csp and "connect-src 'self'" in csp
        assert "http://" not in html and "https://" not in html  # no CDN: the Pi is offline
        async with s.get(_base(live_server) + "/api/map") as r:
            assert await r.json() == {**payload, "map_version": 0}
        live_server.hub.publish({"t": 1.0, "type": "fix", "x": 2.0, "y": 3.0, "z": 0.0})
        async with s.get(_base(live_server) + "/api/state") as r:
            st = await r.json()
        assert st["mode"] == "live" and st["records"][-1]["x"] == 2.0
        assert st["stats"]["clients"] == 0
        async with s.get(_base(live_server) + "/api/session") as r:
            assert r.status == 404  # replay only


async def test_stream_snapshot_then_updates(live_server):
    hub = live_server.hub
    async with aiohttp.ClientSession() as s, s.get(_base(live_server) + "/api/stream") as r:
        assert r.headers["Content-Type"].startswith("text/event-stream")
        assert r.headers["Cache-Control"] == "no-store"
        first = await _read_events(r, 1)
        assert first[0][0] == "snapshot"
        for rec in walk_records(duration_s=1.0):
            hub.publish(rec)
        events = await _read_events(r, 2)
    kinds = {ev for ev, _ in events}
    assert kinds == {"update"}
    recs = [rec for _, body in events for rec in body["records"]]
    assert any(rec["type"] == "fix" for rec in recs)
    assert hub.stats["frames_sent"] >= 3


@pytest.mark.parametrize(
    ("how", "status"),
    [("none", 401), ("query-wrong", 401), ("bearer-wrong", 401), ("query", 200), ("bearer", 200)],
)
async def test_token_is_checked_on_every_endpoint(payload, how, status):
    server = StatusServer(StatusHub(), payload, port=0, token=TOKEN)
    await server.start()
    params, headers = {}, {}
    if how == "query":
        params["token"] = TOKEN
    elif how == "query-wrong":
        params["token"] = TOKEN[:-1] + "x"
    elif how == "bearer":
        headers["Authorization"] = f"Bearer {TOKEN}"
    elif how == "bearer-wrong":
        headers["Authorization"] = "Bearer nope"
    try:
        async with aiohttp.ClientSession() as s:
            for path in ("/", "/api/map", "/api/state", "/api/stream"):
                async with s.get(_base(server) + path, params=params, headers=headers) as r:
                    assert r.status == status, path
                    if status == 401:
                        assert r.headers["WWW-Authenticate"].startswith("Bearer")
    finally:
        await server.stop()


async def test_read_only_and_host_checked(live_server):
    async with aiohttp.ClientSession() as s:
        for method in ("POST", "PUT", "DELETE"):
            async with s.request(method, _base(live_server) + "/api/state") as r:
                assert r.status == 405
        # DNS rebinding: a foreign Host header is refused when there is no token
        async with s.get(_base(live_server) + "/api/state", headers={"Host": "evil.example:80"}) as r:
            assert r.status == 421
        async with s.get(
            _base(live_server) + "/api/state", headers={"Host": f"localhost:{live_server.port}"}
        ) as r:
            assert r.status == 200
        async with s.get(_base(live_server) + "/api/nothing") as r:
            assert r.status == 404


def test_remote_binding_needs_allow_remote_and_token(payload):
    hub = StatusHub()
    with pytest.raises(ConfigError, match="allow_remote"):
        StatusServer(hub, payload, host="0.0.0.0")
    with pytest.raises(ConfigError, match="needs a token"):
        StatusServer(hub, payload, host="0.0.0.0", allow_remote=True)
    with pytest.raises(ConfigError, match="at least 16"):
        StatusServer(hub, payload, host="0.0.0.0", allow_remote=True, token="short")
    with pytest.raises(ConfigError, match="port"):
        StatusServer(hub, payload, port=70000)
    StatusServer(hub, payload, host="0.0.0.0", allow_remote=True, token=TOKEN)  # accepted
    assert is_loopback("127.0.0.2") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("pi.local") and not is_loopback("192.168.1.5")


async def test_port_in_use_is_a_config_error(live_server, payload):
    other = StatusServer(StatusHub(), payload, port=live_server.port)
    with pytest.raises(ConfigError, match="cannot listen"):
        await other.start()


async def test_client_limit_and_stop_ends_open_streams(payload):
    server = StatusServer(StatusHub(rate_hz=20.0), payload, port=0, max_clients=2)
    await server.start()
    async with aiohttp.ClientSession() as s:
        r1 = await s.get(_base(server) + "/api/stream")
        r2 = await s.get(_base(server) + "/api/stream")
        await _read_events(r1, 1)
        await _read_events(r2, 1)
        async with s.get(_base(server) + "/api/stream") as r3:
            assert r3.status == 503
        await asyncio.wait_for(server.stop(), 5)
        # both streams end cleanly instead of hanging
        assert await asyncio.wait_for(r1.content.read(), 5) is not None
        r1.release()
        r2.release()
    assert server.hub.stats["clients"] == 0


async def test_a_browser_that_stops_reading_does_not_slow_publish(payload):
    """A real TCP client that never reads: publish stays O(1), its frames are dropped and counted."""
    hub = StatusHub(rate_hz=50.0, client_queue=4)
    server = StatusServer(hub, payload, port=0)
    await server.start()
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # a tiny window, as a stalled phone has
    sock.setblocking(False)
    loop = asyncio.get_running_loop()
    try:
        await loop.sock_connect(sock, ("127.0.0.1", server.port))
        await loop.sock_sendall(
            sock, f"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n\r\n".encode()
        )
        await asyncio.wait_for(loop.sock_recv(sock, 64), 5)  # the response has started; never read again
        text = "y" * 4000
        for k in range(6000):
            hub.publish({"t": float(k), "type": "say", "command": "x", "text": text})
            if k % 10 == 0:
                await asyncio.sleep(0.001)
        await asyncio.sleep(0.2)
        assert hub.stats["frames_dropped"] > 0
        assert hub.stats["records_published"] == 6000  # every publish returned (it cannot await)
    finally:
        sock.close()
        await server.stop()


async def test_a_server_can_be_started_again_on_the_same_hub(payload):
    hub = StatusHub(rate_hz=20.0)
    for _ in range(2):
        server = StatusServer(hub, payload, port=0)
        await server.start()
        async with aiohttp.ClientSession() as s, s.get(_base(server) + "/api/stream") as r:
            hub.publish({"t": 1.0, "type": "fix", "x": 1.0, "y": 1.0})
            events = await _read_events(r, 1)
            assert events[0][0] == "snapshot"
        await server.stop()
        await server.stop()  # idempotent


async def test_set_map_serves_the_new_map_and_tells_open_streams(live_server, payload):
    hub = live_server.hub
    async with aiohttp.ClientSession() as s, s.get(_base(live_server) + "/api/stream") as r:
        ((_, snap),) = await _read_events(r, 1)
        assert snap["map_version"] == 0
        live_server.set_map({**payload, "name": "rearranged"})
        ((_, update),) = await _read_events(r, 1)  # at once, not at the next heartbeat
        async with s.get(_base(live_server) + "/api/map") as m:
            served = await m.json()
    assert update["map_version"] == 1 == hub.map_version
    assert served["name"] == "rearranged" and served["map_version"] == 1
    with pytest.raises(ConfigError, match="map_info"):
        live_server.set_map(["not", "a", "map"])
    assert live_server.map_info["name"] == "rearranged"  # the old map stays served
