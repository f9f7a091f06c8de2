"""StatusServer: the read-only status page over HTTP (aiohttp), live from a hub or a recorded session.

Endpoints, all ``GET`` (``HEAD`` too); nothing here can control the daemon:

* ``/``            the page (one static HTML file, no CDN: the Pi is offline)
* ``/api/map``     the map payload (:func:`uwbnav.web.map_payload`)
* ``/api/state``   ``{"mode", "now", "records", "stats"}``: the current state as records
* ``/api/stream``  Server-Sent Events: a ``snapshot`` event, then ``update`` events at ``<= rate_hz``
* ``/api/session`` replay only: every record of the session, for the page's own player

Security: loopback by default. Any other interface needs ``allow_remote=True`` and a token; the
token (query ``?token=`` or ``Authorization: Bearer``) is then checked on every request and
stream with :func:`hmac.compare_digest`. Without a token the ``Host`` header must name the
loopback or the configured host, so a web page in the user's browser cannot read the walker's
position through DNS rebinding. No access log is written (a token in a URL would land in it).
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import fcntl
import hashlib
import hmac
import ipaddress
import logging
import re
import socket
import struct
import termios
from collections import deque
from collections.abc import Mapping
from importlib import resources
from typing import Any

from aiohttp import web

from uwbnav.errors import ConfigError
from uwbnav.web import guard as guard_mod
from uwbnav.web.guard import ConnectionGuard
from uwbnav.web.hub import StatusClient, StatusHub, encode_json

log = logging.getLogger(__name__)

MIN_TOKEN_LEN = 16
# A write that cannot drain for this long means the browser is gone or stuck: drop it.
WRITE_TIMEOUT_S = 10.0
DEFAULT_MAX_CLIENTS = 16
# One machine may hold this many streams (tabs); the rest of the slots stay for others.
MAX_STREAMS_PER_PEER = 8
# Slots full: a stream this far behind (frames) gives its slot to a new browser.
EVICT_BACKLOG_FRAMES = 8
# Kernel send buffer of a stream's socket (Linux doubles it): what the kernel may hold for a
# browser that does not read stays small, so the backlog shows up in frames we can count.
STREAM_SNDBUF = 16 * 1024
#: How the messages name each option: config keys for the daemon, ``--options`` for ``view``.
CONFIG_NAMES = {k: f"[status_page] {k}" for k in ("host", "port", "token", "allow_remote")}
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
_SCRIPT_RE = re.compile(r"<script>(.*?)</script>", re.S)


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (``127.0.0.0/8``, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to any interface


def _load_page() -> tuple[bytes, str]:
    """The page's bytes and a Content-Security-Policy that allows exactly its inline script."""
    html = resources.files("uwbnav.web").joinpath("static/index.html").read_text(encoding="utf-8")
    scripts = _SCRIPT_RE.findall(html)
    hashes = " ".join(
        "'sha256-" + base64.b64encode(hashlib.sha256(s.encode()).digest()).decode() + "'" for s in scripts
    )
    script_src = hashes or "'none'"
    csp = (
        f"default-src 'none'; script-src {script_src}; style-src 'unsafe-inline'; "
        "connect-src 'self'; img-src 'self' data:; base-uri 'none'; form-action 'none'; "
        "frame-ancestors 'none'"
    )
    return html.encode(), csp


class StatusServer:
    """Serve the status page for ``hub`` and ``map_info``.

    :param session: record dicts of a recorded session; set by ``uwbnav view`` to switch the page
        to replay (it plays them itself; the stream stays idle).
    :raises ConfigError: non-loopback ``host`` without ``allow_remote`` and a token, a short
        token, a bad port.
    """

    def __init__(
        self,
        hub: StatusHub,
        map_info: dict,
        *,
        host: str = "127.0.0.1",
        port: int = 8765,
        token: str | None = None,
        allow_remote: bool = False,
        session: list[dict] | None = None,
        max_clients: int = DEFAULT_MAX_CLIENTS,
        names: Mapping[str, str] | None = None,
        max_connections: int = guard_mod.MAX_CONNECTIONS,
        max_per_peer: int = guard_mod.MAX_PER_PEER,
        header_timeout_s: float = guard_mod.HEADER_TIMEOUT_S,
        idle_timeout_s: float = guard_mod.IDLE_TIMEOUT_S,
    ) -> None:
        n = {**CONFIG_NAMES, **(names or {})}
        if not isinstance(host, str) or not host:
            raise ConfigError(f"{n['host']} must be an interface address, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError(f"{n['port']} must be an integer 0..65535, got {port!r}")
        if token is not None and (not isinstance(token, str) or len(token) < MIN_TOKEN_LEN):
            raise ConfigError(
                f"{n['token']} must be a string of at least {MIN_TOKEN_LEN} characters "
                "(make one with: python3 -c 'import secrets; print(secrets.token_urlsafe(24))')"
            )
        if token is not None and not token.isascii():
            raise ConfigError(f"{n['token']} must be ASCII (it travels in URLs and headers)")
        if not is_loopback(host):
            if not allow_remote:
                raise ConfigError(
                    f"{n['host']} = {host!r} is not a loopback address; set {n['allow_remote']} "
                    "and a token to serve the page to other machines"
                )
            if token is None:
                raise ConfigError(f"{n['host']} = {host!r} with allow_remote needs a token ({n['token']})")
        if not isinstance(map_info, dict):
            raise ConfigError(f"status page map_info must be a dict, got {type(map_info).__name__}")
        self.hub = hub
        self.map_info = map_info
        self.host = host
        self.token = token
        self.session = session
        self.max_clients = max_clients
        self._port_req = port
        self._port: int | None = None
        self._runner: web.AppRunner | None = None
        self._map_bytes = b""
        self._encode_map()
        self._session_bytes = encode_json({"records": session}).encode() if session is not None else None
        self._page, self._csp = _load_page()
        self._allowed_hosts = LOOPBACK_NAMES | {host.lower()}
        self._streams: set[asyncio.Task[Any]] = set()
        self._names = n
        self._guard_args = {
            "max_connections": max_connections,
            "max_per_peer": max_per_peer,
            "header_timeout_s": header_timeout_s,
            "idle_timeout_s": idle_timeout_s,
        }
        self.guard: ConnectionGuard | None = None
        self._stream_peers: dict[str, int] = {}
        self._stream_clients: dict[StatusClient, str] = {}

    def _encode_map(self) -> None:
        self._map_bytes = encode_json({**self.map_info, "map_version": self.hub.map_version}).encode()

    def set_map(self, map_info: dict) -> None:
        """Serve a new map payload (the daemon reloaded its map); open pages fetch it at once.

        :raises ConfigError: ``map_info`` is not a dict (the old map stays served).
        """
        if not isinstance(map_info, dict):
            raise ConfigError(f"status page map_info must be a dict, got {type(map_info).__name__}")
        self.map_info = map_info
        self.hub.map_changed()
        self._encode_map()

    @property
    def port(self) -> int:
        """The port listened on (the real one when 0 was asked); the requested one before start."""
        return self._port if self._port is not None else self._port_req

    @property
    def url(self) -> str:
        """The page's address (with the token when there is one)."""
        h = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{h}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    async def start(self) -> None:
        """Bind and serve. :raises ConfigError: the address cannot be bound (in use, not local)."""
        if self._runner is not None:
            return
        app = web.Application(middlewares=[self._guard])
        app.router.add_get("/", self._index)
        app.router.add_get("/api/map", self._map)
        app.router.add_get("/api/state", self._state)
        app.router.add_get("/api/stream", self._stream)
        if self.session is not None:
            app.router.add_get("/api/session", self._session)
        app.on_response_prepare.append(self._headers)
        sock = self._bind()
        runner = web.AppRunner(
            app,
            access_log=None,
            handle_signals=False,
            shutdown_timeout=1.0,
            keepalive_timeout=self._guard_args["idle_timeout_s"],
            # aiohttp's defaults (8190) made explicit: a request line or header is bounded.
            max_line_size=8190,
            max_field_size=8190,
        )
        await runner.setup()
        assert runner.server is not None
        # Our own accept loop instead of a Site: it enforces the caps and timeouts and keeps
        # accept errors to one line per burst (uwbnav.web.guard).
        self.guard = ConnectionGuard(sock, runner.server, **self._guard_args)
        try:
            self.guard.start()
        except BaseException:
            await runner.cleanup()
            sock.close()
            raise
        self._runner = runner
        self._port = sock.getsockname()[1]
        log.info("status page at http://%s:%d/", self.host, self._port)

    def _bind(self) -> socket.socket:
        try:
            infos = socket.getaddrinfo(self.host, self._port_req, type=socket.SOCK_STREAM)
        except socket.gaierror as e:
            raise ConfigError(f"{self._names['host']} = {self.host!r} cannot be resolved ({e})") from e
        family, _, _, _, addr = infos[0]
        sock = socket.socket(family, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(addr)
            sock.listen(64)
            sock.setblocking(False)
        except OSError as e:
            sock.close()
            raise ConfigError(
                f"{self._names['host']}/{self._names['port']}: cannot listen on {self.host}:{self._port_req} "
                f"({e.strerror or e}); choose another port or host"
            ) from e
        return sock

    async def stop(self) -> None:
        """End the streams, close the listener; idempotent. The hub stays usable."""
        runner, self._runner = self._runner, None
        if runner is None:
            return
        await self.hub.close()  # every stream gets its end marker and returns by itself
        if self._streams:
            _, stuck = await asyncio.wait(list(self._streams), timeout=WRITE_TIMEOUT_S / 5)
            for task in stuck:
                task.cancel()
            for task in stuck:
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await task
        if self.guard is not None:
            await self.guard.close()
        await runner.cleanup()

    # ---- request handling -----------------------------------------------------------------

    def _authorised(self, request: web.Request) -> bool:
        if self.token is None:
            host = request.host.lower()
            if host.startswith("["):
                host = host[1 : host.find("]")] if "]" in host else host
            else:
                host = host.rsplit(":", 1)[0]
            return host in self._allowed_hosts
        given = request.query.get("token")
        if given is None:
            auth = request.headers.get("Authorization", "")
            if auth[:7].lower() == "bearer ":
                given = auth[7:].strip()
        if given is None:
            return False
        return hmac.compare_digest(given.encode("utf-8", "replace"), self.token.encode())

    @web.middleware
    async def _guard(self, request: web.Request, handler) -> web.StreamResponse:
        # The headers are in: no header timeout from here; the idle one starts after the reply.
        g, transport = self.guard, request.transport
        if g is not None:
            g.request_started(transport)
        try:
            return await self._checked(request, handler)
        finally:
            if g is not None:
                g.request_finished(transport)

    async def _checked(self, request: web.Request, handler) -> web.StreamResponse:
        if request.method not in ("GET", "HEAD"):
            raise web.HTTPMethodNotAllowed(request.method, ["GET", "HEAD"], text="read-only\n")
        if not self._authorised(request):
            if self.token is None:
                raise web.HTTPMisdirectedRequest(text="unexpected Host header\n")
            raise web.HTTPUnauthorized(
                text="missing or wrong token\n", headers={"WWW-Authenticate": 'Bearer realm="uwbnav"'}
            )
        return await handler(request)

    async def _headers(self, request: web.Request, response: web.StreamResponse) -> None:
        response.headers.pop("Server", None)
        response.headers["X-Content-Type-Options"] = "nosniff"
        response.headers["Referrer-Policy"] = "no-referrer"
        response.headers["X-Frame-Options"] = "DENY"
        response.headers["Cache-Control"] = "no-store"
        if request.path == "/":
            response.headers["Content-Security-Policy"] = self._csp

    async def _index(self, request: web.Request) -> web.Response:
        return web.Response(body=self._page, content_type="text/html", charset="utf-8")

    async def _map(self, request: web.Request) -> web.Response:
        return web.Response(body=self._map_bytes, content_type="application/json")

    async def _state(self, request: web.Request) -> web.Response:
        body = self.hub.snapshot()
        body["mode"] = "replay" if self.session is not None else "live"
        body["stats"] = self.stats
        return web.Response(text=encode_json(body), content_type="application/json")

    @property
    def stats(self) -> dict[str, int]:
        """The hub's counters plus the connection guard's."""
        out = dict(self.hub.stats)
        if self.guard is not None:
            out.update(self.guard.stats.as_dict())
        return out

    async def _session(self, request: web.Request) -> web.Response:
        resp = web.Response(body=self._session_bytes, content_type="application/json")
        resp.enable_compression()
        return resp

    async def _stream(self, request: web.Request) -> web.StreamResponse:
        if self._runner is None:
            raise web.HTTPServiceUnavailable(text="shutting down\n")
        peer = str(request.remote or "?")
        if self._stream_peers.get(peer, 0) >= MAX_STREAMS_PER_PEER and not self._evict_stalled(peer):
            raise web.HTTPServiceUnavailable(
                text="too many status page streams from this address\n", headers={"Retry-After": "10"}
            )
        if self.hub.stats["clients"] >= self.max_clients and not self._evict_stalled(None):
            raise web.HTTPServiceUnavailable(
                text="too many status page clients\n", headers={"Retry-After": "10"}
            )
        resp = web.StreamResponse(
            headers={"Content-Type": "text/event-stream", "X-Accel-Buffering": "no"},
        )
        transport = request.transport
        sock = transport.get_extra_info("socket") if transport is not None else None
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, STREAM_SNDBUF)
        await resp.prepare(request)
        wire = _Wire(transport, sock, chunked=resp.chunked)
        client = self.hub.subscribe()
        client.in_flight = wire.unacked_frames
        client.drop = wire.abort
        self._stream_clients[client] = peer
        self._stream_peers[peer] = self._stream_peers.get(peer, 0) + 1
        task = asyncio.current_task()
        if task is not None:
            self._streams.add(task)
        try:
            while True:
                frame = await client.get()
                if frame is None:
                    break
                wire.wrote(len(frame))
                await asyncio.wait_for(resp.write(frame), WRITE_TIMEOUT_S)
        except (ConnectionError, TimeoutError, RuntimeError):
            pass  # the browser went away, stopped reading or was cut off: nothing to report
        finally:
            self.hub.unsubscribe(client)
            self._stream_clients.pop(client, None)
            left = self._stream_peers.get(peer, 1) - 1
            if left > 0:
                self._stream_peers[peer] = left
            else:
                self._stream_peers.pop(peer, None)
            if task is not None:
                self._streams.discard(task)
        return resp

    def _evict_stalled(self, peer: str | None) -> bool:
        """Cut off the stream (of ``peer``, or anyone's) furthest behind, if it is stalled."""
        cands = [c for c, p in self._stream_clients.items() if peer is None or p == peer]
        if not cands:
            return False
        worst = max(cands, key=lambda c: c.backlog())
        if worst.backlog() < EVICT_BACKLOG_FRAMES:
            return False
        log.info("status page: a stream %d frames behind gave its slot to a new one", worst.backlog())
        self.hub.drop_client(worst)
        self._stream_clients.pop(worst, None)
        return True


class _Wire:
    """Frames written to one stream whose bytes the browser's TCP has not acknowledged yet.

    The kernel reports unacknowledged bytes (``SIOCOUTQ``) and asyncio its own write buffer;
    with the frame boundaries kept here that becomes a count of frames, so a browser that does
    not read is measured in frames, not in however much the kernel buffers happen to absorb.
    """

    def __init__(self, transport: Any, sock: Any, *, chunked: bool) -> None:
        self.transport = transport
        self.fd = sock.fileno() if sock is not None else -1
        self.chunked = chunked
        self.total = 0
        self.ends: deque[int] = deque()

    def wrote(self, n: int) -> None:
        """A frame of ``n`` bytes goes to the socket now (plus its chunk header and trailer)."""
        if self.chunked:
            n += len(f"{n:x}") + 4
        self.total += n
        self.ends.append(self.total)

    def unacked_frames(self) -> int:
        """How many written frames are not yet acknowledged by the browser."""
        pending = 0
        if self.transport is not None:
            with contextlib.suppress(Exception):
                pending += int(self.transport.get_write_buffer_size())
        if self.fd >= 0:
            try:
                raw = fcntl.ioctl(self.fd, termios.TIOCOUTQ, b"\0\0\0\0")  # SIOCOUTQ
                pending += struct.unpack("i", raw)[0]
            except OSError:
                pass
        acked = self.total - pending
        while self.ends and self.ends[0] <= acked:
            self.ends.popleft()
        return len(self.ends)

    def abort(self) -> None:
        """Close the connection at once, dropping what is still buffered for it."""
        if self.transport is not None:
            self.transport.abort()
