"""The status page's own accept loop: caps, timeouts and quiet accept errors (issue 14).

aiohttp serves HTTP; this module decides which TCP connections it gets to serve, so that no
browser or attacker can use the page to hurt guidance or the session log:

* **caps**: at most :data:`MAX_CONNECTIONS` connections in all and :data:`MAX_PER_PEER` from one
  address. A new connection over a cap takes the place of the oldest connection that is not in a
  request (a half-open slow-loris socket or an idle keep-alive); if every one is busy the new one
  is closed at once. So a flood can never keep a real request out for long, and never costs more
  than the caps in descriptors (the unit's ``LimitNOFILE`` is sized on them).
* **timeouts**: a connection must finish its request headers within :data:`HEADER_TIMEOUT_S` of
  connecting, and may sit idle between requests for :data:`IDLE_TIMEOUT_S`; then it is closed.
* **accept errors** (EMFILE, ENFILE, ENOBUFS, ENOMEM) pause accepting for
  :data:`ACCEPT_PAUSE_S` and are logged once per burst, with one summary line when accepting
  works again, instead of a traceback for every failed ``accept()``.

Long streams (SSE) are requests in progress: their own backlog bound lives in the server and
the hub (frames, not kernel buffers).
"""

from __future__ import annotations

import asyncio
import errno
import logging
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

log = logging.getLogger(__name__)

# Why these values:
# - a browser sends its request headers within milliseconds; 10 s covers a phone on bad Wi-Fi;
HEADER_TIMEOUT_S = 10.0
# - a page fetches /api/map and /api/state once, then holds one stream: idle keep-alives are waste;
IDLE_TIMEOUT_S = 10.0
# - a handful of browsers at ~4 connections each; 64 sockets is nothing for the Pi and bounds the fds;
MAX_CONNECTIONS = 64
# - one machine (one tab or six) needs a few; loopback (ssh -L) is one peer for every viewer;
MAX_PER_PEER = 16
# - after EMFILE & co. the listening socket stays readable: without a pause the loop would spin;
ACCEPT_PAUSE_S = 0.5
# - accepts handled per readable event, so a flood shares the loop with the guidance tick;
ACCEPT_BATCH = 16
RESOURCE_ERRNOS = frozenset({errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM})


@dataclass(eq=False)
class Conn:
    """One accepted connection."""

    peer: str
    since: float
    transport: asyncio.BaseTransport | None = None
    busy: int = 0  # requests in progress (an SSE stream is one for its whole life)
    timer: asyncio.TimerHandle | None = None
    closed: bool = False


@dataclass
class GuardStats:
    """Counters for ``/api/state`` and the benchmark."""

    accepted: int = 0
    refused_busy: int = 0  # over a cap with every connection busy
    evicted: int = 0  # an idle or half-open connection closed for a new one
    header_timeouts: int = 0
    idle_timeouts: int = 0
    accept_errors: int = 0
    accept_bursts: int = 0
    open: int = 0
    peers: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, int]:
        """JSON-able counters (peers as a count only: addresses stay out of the page)."""
        return {
            "conn_accepted": self.accepted,
            "conn_open": self.open,
            "conn_peers": len(self.peers),
            "conn_refused_busy": self.refused_busy,
            "conn_evicted": self.evicted,
            "conn_header_timeouts": self.header_timeouts,
            "conn_idle_timeouts": self.idle_timeouts,
            "accept_errors": self.accept_errors,
            "accept_error_bursts": self.accept_bursts,
        }


class _Tracked(asyncio.Protocol):
    """Passes every protocol call on to aiohttp's handler and tells the guard when it ends."""

    def __init__(self, inner: Any, conn: Conn, guard: ConnectionGuard) -> None:
        self.inner = inner
        self.conn = conn
        self.guard = guard

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        if self.conn.closed:  # evicted while its transport was being made
            transport.abort()  # type: ignore[attr-defined]
            return
        self.conn.transport = transport
        self.guard._by_transport[transport] = self.conn
        self.inner.connection_made(transport)

    def data_received(self, data: bytes) -> None:
        self.inner.data_received(data)

    def eof_received(self) -> bool | None:
        return self.inner.eof_received()

    def pause_writing(self) -> None:
        self.inner.pause_writing()

    def resume_writing(self) -> None:
        self.inner.resume_writing()

    def connection_lost(self, exc: Exception | None) -> None:
        was_made = self.conn.transport is not None
        self.guard._forget(self.conn)
        if was_made:
            self.inner.connection_lost(exc)


class ConnectionGuard:
    """Accepts on ``sock`` and hands admitted connections to ``protocol_factory`` (aiohttp's server)."""

    def __init__(
        self,
        sock: socket.socket,
        protocol_factory: Callable[[], Any],
        *,
        max_connections: int = MAX_CONNECTIONS,
        max_per_peer: int = MAX_PER_PEER,
        header_timeout_s: float = HEADER_TIMEOUT_S,
        idle_timeout_s: float = IDLE_TIMEOUT_S,
    ) -> None:
        self.sock = sock
        self.factory = protocol_factory
        self.max_connections = max_connections
        self.max_per_peer = max_per_peer
        self.header_timeout_s = header_timeout_s
        self.idle_timeout_s = idle_timeout_s
        self.stats = GuardStats()
        self._conns: dict[Conn, None] = {}  # insertion order = age
        self._by_transport: dict[Any, Conn] = {}
        self._loop: asyncio.AbstractEventLoop | None = None
        self._tasks: set[asyncio.Task[Any]] = set()
        self._reading = False
        self._resume: asyncio.TimerHandle | None = None
        self._burst: tuple[float, int, str] | None = None  # (start, failures, first error)

    # ---- lifecycle ------------------------------------------------------------------------

    def start(self) -> None:
        """Start accepting (call inside the running loop)."""
        self._loop = asyncio.get_running_loop()
        self._add_reader()

    async def close(self) -> None:
        """Stop accepting and close every connection; the listening socket is closed too."""
        self._remove_reader()
        if self._resume is not None:
            self._resume.cancel()
        for conn in list(self._conns):
            self._close(conn, abort=True)
        for t in list(self._tasks):
            t.cancel()
        if self._tasks:
            await asyncio.gather(*self._tasks, return_exceptions=True)
        self.sock.close()

    def _add_reader(self) -> None:
        if not self._reading and self._loop is not None and self.sock.fileno() >= 0:
            self._loop.add_reader(self.sock.fileno(), self._on_readable)
            self._reading = True

    def _remove_reader(self) -> None:
        if self._reading and self._loop is not None:
            self._loop.remove_reader(self.sock.fileno())
            self._reading = False

    # ---- accepting ------------------------------------------------------------------------

    def _on_readable(self) -> None:
        for _ in range(ACCEPT_BATCH):
            try:
                s, addr = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionAbortedError:  # the client gave up before we got to it
                continue
            except OSError as e:
                self._accept_failed(e)
                return
            self._accept_ok()
            self._admit(s, addr)

    def _accept_failed(self, e: OSError) -> None:
        self.stats.accept_errors += 1
        now = time.monotonic()
        if self._burst is None:
            self.stats.accept_bursts += 1
            name = errno.errorcode.get(e.errno or 0, str(e.errno))
            self._burst = (now, 1, name)
            log.warning(
                "status page: accept() failed (%s: %s); pausing accepts %.1f s at a time until it works "
                "(this is logged once per burst)",
                name,
                e.strerror or e,
                ACCEPT_PAUSE_S,
            )
        else:
            start, n, name = self._burst
            self._burst = (start, n + 1, name)
        # The pending connection stays in the kernel's backlog, so the socket stays readable:
        # stop watching it for a moment instead of spinning on the same failure.
        self._remove_reader()
        if self._loop is not None:
            self._resume = self._loop.call_later(ACCEPT_PAUSE_S, self._add_reader)

    def _accept_ok(self) -> None:
        if self._burst is not None:
            start, n, name = self._burst
            self._burst = None
            log.warning(
                "status page: accepting again after %d failed accept() calls (%s) in %.1f s",
                n,
                name,
                time.monotonic() - start,
            )

    def _admit(self, s: socket.socket, addr: Any) -> None:
        peer = str(addr[0]) if isinstance(addr, tuple) and addr else "unix"
        s.setblocking(False)
        if not self._make_room(peer):
            self.stats.refused_busy += 1
            s.close()
            return
        conn = Conn(peer, time.monotonic())
        self._conns[conn] = None
        self.stats.accepted += 1
        self.stats.open += 1
        self.stats.peers[peer] = self.stats.peers.get(peer, 0) + 1
        assert self._loop is not None
        conn.timer = self._loop.call_later(self.header_timeout_s, self._expire, conn, "header")
        proto = _Tracked(self.factory(), conn, self)
        task = self._loop.create_task(self._connect(s, proto, conn))
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def _connect(self, s: socket.socket, proto: _Tracked, conn: Conn) -> None:
        assert self._loop is not None
        try:
            await self._loop.connect_accepted_socket(lambda: proto, sock=s)
        except OSError as e:  # EMFILE while making the transport: same story as accept()
            self._forget(conn)
            s.close()
            self._accept_failed(e)

    def _make_room(self, peer: str) -> bool:
        """Free a slot for a new connection from ``peer``; False if every candidate is busy."""
        if self.stats.peers.get(peer, 0) >= self.max_per_peer:
            victim = next((c for c in self._conns if c.peer == peer and not c.busy), None)
            if victim is None:
                return False
            self._close(victim)
            self.stats.evicted += 1
        if len(self._conns) >= self.max_connections:
            victim = next((c for c in self._conns if not c.busy), None)
            if victim is None:
                return False
            self._close(victim)
            self.stats.evicted += 1
        return True

    # ---- requests -------------------------------------------------------------------------

    def request_started(self, transport: Any) -> None:
        """The headers of a request are in (the server's middleware calls this)."""
        conn = self._by_transport.get(transport)
        if conn is None:
            return
        conn.busy += 1
        if conn.timer is not None:
            conn.timer.cancel()
            conn.timer = None

    def request_finished(self, transport: Any) -> None:
        """The response is out; the connection is idle until its next request."""
        conn = self._by_transport.get(transport)
        if conn is None or conn.closed:
            return
        conn.busy = max(0, conn.busy - 1)
        if conn.busy == 0 and self._loop is not None:
            conn.timer = self._loop.call_later(self.idle_timeout_s, self._expire, conn, "idle")

    def _expire(self, conn: Conn, why: str) -> None:
        conn.timer = None
        if conn.busy or conn.closed:
            return
        if why == "header":
            self.stats.header_timeouts += 1
        else:
            self.stats.idle_timeouts += 1
        self._close(conn)

    def _close(self, conn: Conn, abort: bool = True) -> None:
        if conn.transport is not None and not conn.closed:
            # abort: nothing worth sending is pending on an idle or half-open socket
            conn.transport.abort() if abort else conn.transport.close()  # type: ignore[attr-defined]
        self._forget(conn)

    def _forget(self, conn: Conn) -> None:
        if conn.closed:
            return
        conn.closed = True
        if conn.timer is not None:
            conn.timer.cancel()
            conn.timer = None
        self._conns.pop(conn, None)
        if conn.transport is not None:
            self._by_transport.pop(conn.transport, None)
        self.stats.open -= 1
        n = self.stats.peers.get(conn.peer, 0) - 1
        if n > 0:
            self.stats.peers[conn.peer] = n
        else:
            self.stats.peers.pop(conn.peer, None)
