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
import hashlib
import hmac
import ipaddress
import logging
import re
import socket
from importlib import resources
from typing import Any

from aiohttp import web

from uwbnav.errors import ConfigError
from uwbnav.web.hub import StatusHub, encode_json

log = logging.getLogger(__name__)

MIN_TOKEN_LEN = 16
# A write that cannot drain for this long means the browser is gone or stuck: drop it.
WRITE_TIMEOUT_S = 10.0
DEFAULT_MAX_CLIENTS = 16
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
    ) -> None:
        if not isinstance(host, str) or not host:
            raise ConfigError(f"[status_page] host must be an interface address, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError(f"[status_page] port must be an integer 0..65535, got {port!r}")
        if token is not None and (not isinstance(token, str) or len(token) < MIN_TOKEN_LEN):
            raise ConfigError(
                f"[status_page] token must be a string of at least {MIN_TOKEN_LEN} characters "
                "(make one with: python3 -c 'import secrets; print(secrets.token_urlsafe(24))')"
            )
        if token is not None and not token.isascii():
            raise ConfigError("[status_page] token must be ASCII (it travels in URLs and headers)")
        if not is_loopback(host):
            if not allow_remote:
                raise ConfigError(
                    f"[status_page] host = {host!r} is not a loopback address; set allow_remote = true "
                    "and a token to serve the page to other machines"
                )
            if token is None:
                raise ConfigError(f"[status_page] host = {host!r} with allow_remote needs a token")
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
        runner = web.AppRunner(app, access_log=None, handle_signals=False, shutdown_timeout=1.0)
        await runner.setup()
        site = web.SockSite(runner, sock)
        try:
            await site.start()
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
            raise ConfigError(f"[status_page] host = {self.host!r} cannot be resolved ({e})") from e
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
                f"[status_page] cannot listen on {self.host}:{self._port_req} ({e.strerror or e}); "
                "choose another port or host"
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
        body["stats"] = self.hub.stats
        return web.Response(text=encode_json(body), content_type="application/json")

    async def _session(self, request: web.Request) -> web.Response:
        resp = web.Response(body=self._session_bytes, content_type="application/json")
        resp.enable_compression()
        return resp

    async def _stream(self, request: web.Request) -> web.StreamResponse:
        if self._runner is None:
            raise web.HTTPServiceUnavailable(text="shutting down\n")
        if self.hub.stats["clients"] >= self.max_clients:
            raise web.HTTPServiceUnavailable(
                text="too many status page clients\n", headers={"Retry-After": "10"}
            )
        resp = web.StreamResponse(
            headers={"Content-Type": "text/event-stream", "X-Accel-Buffering": "no"},
        )
        await resp.prepare(request)
        client = self.hub.subscribe()
        task = asyncio.current_task()
        if task is not None:
            self._streams.add(task)
        try:
            while True:
                frame = await client.get()
                if frame is None:
                    break
                await asyncio.wait_for(resp.write(frame), WRITE_TIMEOUT_S)
        except (ConnectionError, TimeoutError):
            pass  # the browser went away or stopped reading: nothing to report to anyone
        finally:
            self.hub.unsubscribe(client)
            if task is not None:
                self._streams.discard(task)
        return resp
