"""StatusHub: coalesces the daemon's records into the page's state and fans frames out to browsers.

The daemon calls :meth:`StatusHub.publish` for every record it handles. That call is the only
cost the status page puts on the guidance loop, so it is a few dict writes: no encoding, no I/O,
no await, and it swallows its own errors (a status page must never take guidance down).

Frames are built at most ``rate_hz`` times a second by one pump task that exists only while a
browser is connected: the records that changed since the last frame are encoded to JSON once and
the same bytes are offered to every client's bounded queue. A client whose queue is full (a slow
phone, a dead Wi-Fi link) loses frames; they are counted, and once its queue has room again it
gets a full snapshot so its picture heals instead of staying wrong.

"Sample" records (ranges per anchor, the fix, the heading, unknown types per type) coalesce:
only the latest of each goes into the next frame. "Event" records (plan, say, status, button)
are queued in order, bounded, so no spoken instruction is skipped on a healthy connection.

Call ``publish`` from the daemon's event-loop thread (or hop in with ``call_soon_threadsafe``).
The hub keeps a reference to each published dict: do not mutate it afterwards.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from uwbnav.errors import ConfigError
from uwbnav.logs.recorder import json_default

# Why these values:
# - a heartbeat every second lets the page show "stale" within a few seconds and makes a write
#   to a dead socket fail (and the client be dropped) even when the daemon is idle;
HEARTBEAT_S = 1.0
# - 1200 fixes is two minutes at 10 Hz: a whole trip in the paper's room, a few tens of kB;
TRACK_LEN = 1200
# - instructions kept for a page that connects mid-trip;
SAYS_KEPT = 8
# - a frame can carry this many events; more inside 1/rate_hz means something is looping;
EVENTS_PER_FRAME = 64
# - distinct anchor ids / unknown record types held, against a source sending garbage ids.
MAX_SLOTS = 64
# - a browser that has not taken this many frames (queued + unacknowledged on the socket; 10 s
#   of updates at 5 Hz, 50 s of heartbeats) is not reading: it is cut off and its slot freed.
#   A slow phone that catches up within that is healed by a snapshot instead.
MAX_BACKLOG_FRAMES = 50
RATE_MAX_HZ = 50.0

SAMPLE_KINDS = ("range", "fix", "heading")
EVENT_KINDS = ("plan", "say", "status", "button")


def _t_of(rec: dict[str, Any]) -> float:
    t = rec.get("t")
    if isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t):
        return float(t)
    return -math.inf


def _sanitize(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _sanitize(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_sanitize(v) for v in obj]
    return obj


def encode_json(obj: Any) -> str:
    """Compact JSON the browser can parse: NaN/inf become ``null`` (``JSON.parse`` rejects NaN)."""
    try:
        return json.dumps(obj, separators=(",", ":"), allow_nan=False, default=json_default)
    except ValueError:
        return json.dumps(_sanitize(obj), separators=(",", ":"), allow_nan=False, default=json_default)


def slim_fix(rec: dict[str, Any]) -> dict[str, Any]:
    """The part of a fix the track needs (snapshots carry hundreds of them)."""
    return {
        "t": rec.get("t"),
        "type": "fix",
        "x": rec.get("x"),
        "y": rec.get("y"),
        "valid": rec.get("valid", True),
        "error_m": rec.get("error_m", 0.0),
    }


class StatusClient:
    """One connected browser: a bounded queue of encoded SSE frames (``None`` = end of stream).

    ``in_flight`` (set by the server) counts frames already written to the socket whose bytes
    the browser has not acknowledged; ``drop`` (set by the server) cuts the connection. The
    hub drops a client whose :meth:`backlog` reaches :data:`MAX_BACKLOG_FRAMES`.
    """

    __slots__ = ("drop", "dropped", "in_flight", "queue", "resync", "sent")

    def __init__(self, maxsize: int) -> None:
        self.queue: asyncio.Queue[bytes | None] = asyncio.Queue(maxsize=maxsize)
        self.dropped = 0
        self.sent = 0
        self.resync = False
        self.in_flight: Callable[[], int] | None = None
        self.drop: Callable[[], None] | None = None

    def backlog(self) -> int:
        """Frames this browser has not taken yet: queued here plus unacknowledged on the wire."""
        n = self.queue.qsize()
        if self.in_flight is not None:
            # a socket that is going away has no backlog worth measuring
            with contextlib.suppress(Exception):
                n += self.in_flight()
        return n

    async def get(self) -> bytes | None:
        """The next frame to write, or ``None`` when the hub closes the stream."""
        frame = await self.queue.get()
        if frame is not None:
            self.sent += 1
        return frame


class StatusHub:
    """Coalesce published records; deliver frames to subscribed clients at ``<= rate_hz``.

    :param rate_hz: most frames a second per client (5 Hz looks live and costs the Pi nothing).
    :param client_queue: frames held per client before new ones are dropped (32 = 6 s at 5 Hz).
    """

    def __init__(self, *, rate_hz: float = 5.0, client_queue: int = 32) -> None:
        if (
            isinstance(rate_hz, bool)
            or not isinstance(rate_hz, int | float)
            or not (0 < rate_hz <= RATE_MAX_HZ)
        ):
            raise ConfigError(f"[status_page] rate_hz must be in (0, {RATE_MAX_HZ:g}], got {rate_hz!r}")
        if isinstance(client_queue, bool) or not isinstance(client_queue, int) or client_queue < 2:
            raise ConfigError(f"status page client_queue must be an integer >= 2, got {client_queue!r}")
        self.rate_hz = float(rate_hz)
        self.client_queue = client_queue
        self._period_s = 1.0 / self.rate_hz
        # current state, for snapshots
        self._fix: dict[str, Any] | None = None
        self._track: deque[dict[str, Any]] = deque(maxlen=TRACK_LEN)
        self._ranges: dict[str, dict[str, Any]] = {}
        self._heading: dict[str, Any] | None = None
        self._plan: dict[str, Any] | None = None
        self._says: deque[dict[str, Any]] = deque(maxlen=SAYS_KEPT)
        self._statuses: dict[str, dict[str, Any]] = {}
        self._button: dict[str, Any] | None = None
        self._others: dict[str, dict[str, Any]] = {}
        # what changed since the last frame
        self._dirty: dict[str, dict[str, Any]] = {}
        self._events: deque[dict[str, Any]] = deque(maxlen=EVENTS_PER_FRAME)
        # stream clock: the latest record time, extrapolated by the monotonic clock between records
        self._latest_t: float | None = None
        self._latest_mono = 0.0
        self._clients: set[StatusClient] = set()
        self.map_version = 0  # bumped by map_changed(); every frame carries it
        self._pump_task: asyncio.Task[None] | None = None
        self._seq = 0
        self._last_frame_mono = 0.0
        self._closed = False
        self._frames_sent_closed = 0  # frames sent by clients that have gone
        self._frames_dropped = 0
        self._snapshots = 0
        self._published = 0
        self._rejected = 0
        self._errors = 0
        self._events_overflow = 0
        self._slots_overflow = 0
        self._clients_dropped = 0

    # ---- the daemon side ------------------------------------------------------------------

    def publish(self, record: dict) -> None:
        """Take one record dict (``Record.to_dict()`` form; a record object also works).

        O(1), never blocks, never raises: a record it cannot use is counted and ignored.
        """
        try:
            if not isinstance(record, dict):
                to_dict = getattr(record, "to_dict", None)
                if to_dict is None:
                    self._rejected += 1
                    return
                record = to_dict()
                if not isinstance(record, dict):
                    self._rejected += 1
                    return
            kind = record.get("type", "range")  # docs/formats.md: a line without type is a range
            t = record.get("t")
            if (
                isinstance(t, int | float)
                and not isinstance(t, bool)
                and math.isfinite(t)
                and (self._latest_t is None or t >= self._latest_t)
            ):
                self._latest_t = float(t)
                self._latest_mono = time.monotonic()
            if kind == "range":
                anchor = str(record.get("anchor"))
                if anchor not in self._ranges and len(self._ranges) >= MAX_SLOTS:
                    self._slots_overflow += 1
                    return
                self._ranges[anchor] = record
                self._dirty["range:" + anchor] = record
            elif kind == "fix":
                self._fix = record
                self._track.append(record)
                self._dirty["fix"] = record
            elif kind == "heading":
                self._heading = record
                self._dirty["heading"] = record
            elif kind in EVENT_KINDS:
                if kind == "plan":
                    self._plan = record
                elif kind == "say":
                    self._says.append(record)
                elif kind == "status":
                    source = str(record.get("source"))
                    if source not in self._statuses and len(self._statuses) >= MAX_SLOTS:
                        self._slots_overflow += 1
                        return
                    self._statuses[source] = record
                else:
                    self._button = record
                if len(self._events) == EVENTS_PER_FRAME:
                    self._events_overflow += 1  # the deque drops the oldest
                self._events.append(record)
            else:
                key = str(kind)
                if key not in self._others and len(self._others) >= MAX_SLOTS:
                    self._slots_overflow += 1
                    return
                self._others[key] = record
                self._dirty["other:" + key] = record
            self._published += 1
        except Exception:
            self._errors += 1

    def map_changed(self) -> None:
        """The map was replaced (the daemon reloaded it): the pages fetch ``/api/map`` again.

        The next frame goes out at once (not at the next heartbeat) and carries the new
        ``map_version``; :meth:`StatusServer.set_map` calls this.
        """
        self.map_version += 1
        self._last_frame_mono = -math.inf

    @property
    def stats(self) -> dict[str, int]:
        """Counters: ``clients``, ``frames_sent``, ``frames_dropped`` and what ``publish`` ignored."""
        return {
            "clients": len(self._clients),
            "frames_sent": self._frames_sent_closed + sum(c.sent for c in self._clients),
            "frames_dropped": self._frames_dropped,
            "snapshots_sent": self._snapshots,
            "records_published": self._published,
            "records_rejected": self._rejected,
            "publish_errors": self._errors,
            "events_overflow": self._events_overflow,
            "slots_overflow": self._slots_overflow,
            "clients_dropped_slow": self._clients_dropped,
        }

    # ---- state ----------------------------------------------------------------------------

    def now(self) -> float | None:
        """The stream's current time: the latest record time plus the wall time since it came."""
        if self._latest_t is None:
            return None
        return self._latest_t + (time.monotonic() - self._latest_mono)

    def snapshot(self) -> dict[str, Any]:
        """The whole current state as ``{"now", "map_version", "records"}``: replaying ``records``
        rebuilds it."""
        recs: list[dict[str, Any]] = [slim_fix(f) for f in self._track if f is not self._fix]
        for r in (self._fix, self._heading, self._plan, self._button):
            if r is not None:
                recs.append(r)
        recs.extend(self._ranges.values())
        recs.extend(self._statuses.values())
        recs.extend(self._says)
        recs.extend(self._others.values())
        recs.sort(key=_t_of)  # stable: the track stays in publish order within equal times
        return {"now": self.now(), "map_version": self.map_version, "records": recs}

    # ---- the browser side -----------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """True after :meth:`close` until the next client subscribes."""
        return self._closed

    def subscribe(self) -> StatusClient:
        """A new client, primed with a snapshot; starts the pump. Call from inside the event loop."""
        self._closed = False  # a server started again after a stop reuses its hub
        client = StatusClient(self.client_queue)
        if not self._clients:
            # nobody saw the pending changes, and the snapshot below already holds them
            self._dirty = {}
            self._events.clear()
        client.queue.put_nowait(self._frame_bytes("snapshot", self.snapshot()))
        self._snapshots += 1
        self._clients.add(client)
        if self._pump_task is None or self._pump_task.done():
            self._pump_task = asyncio.get_running_loop().create_task(self._pump(), name="status-hub-pump")
        return client

    def drop_client(self, client: StatusClient) -> None:
        """Cut off a client that does not read (its connection is closed by ``client.drop``)."""
        self._clients_dropped += 1
        self._frames_dropped += client.queue.qsize()
        self.unsubscribe(client)
        drop = client.drop
        client.drop = None
        if drop is not None:
            try:
                drop()
            except Exception:
                self._errors += 1

    def unsubscribe(self, client: StatusClient) -> None:
        """Forget a client (its connection ended); idempotent."""
        if client in self._clients:
            self._clients.discard(client)
            self._frames_sent_closed += client.sent

    async def close(self) -> None:
        """End every stream and stop the pump; ``publish`` keeps working (it is cheap)."""
        self._closed = True
        for c in list(self._clients):
            self._end_stream(c)
        task, self._pump_task = self._pump_task, None
        if task is not None and not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    def _end_stream(self, client: StatusClient) -> None:
        while True:  # make room for the end marker: a closing client needs no old frames
            try:
                client.queue.put_nowait(None)
                return
            except asyncio.QueueFull:
                client.queue.get_nowait()

    async def _pump(self) -> None:
        while self._clients and not self._closed:
            await asyncio.sleep(self._period_s)
            self.flush()

    def _frame_bytes(self, event: str, body: dict[str, Any]) -> bytes:
        self._seq += 1
        body["seq"] = self._seq
        body["kind"] = event
        return f"id: {self._seq}\nevent: {event}\ndata: {encode_json(body)}\n\n".encode()

    def flush(self) -> int:
        """Build one frame from what changed and offer it to every client; returns clients reached.

        The pump calls this every ``1 / rate_hz`` s while a client is connected; tests and the
        benchmark call it directly. With nothing new it sends a heartbeat once a second.
        """
        mono = time.monotonic()
        if not self._dirty and not self._events:
            if mono - self._last_frame_mono < HEARTBEAT_S:
                return 0
            records: list[dict[str, Any]] = []
        else:
            records = [*self._dirty.values(), *self._events]
            records.sort(key=_t_of)
            self._dirty = {}
            self._events.clear()
        self._last_frame_mono = mono
        if not self._clients:
            return 0
        body = {"now": self.now(), "map_version": self.map_version, "records": records}
        frame = self._frame_bytes("update", body)
        snap: bytes | None = None
        reached = 0
        for c in list(self._clients):
            if c.drop is not None and c.backlog() >= MAX_BACKLOG_FRAMES:
                self.drop_client(c)
                continue
            q = c.queue
            if c.resync:
                # the client missed frames: a full snapshot replaces them once there is room
                if q.maxsize - q.qsize() < 1:
                    self._frames_dropped += 1
                    c.dropped += 1
                    continue
                if snap is None:
                    snap = self._frame_bytes("snapshot", self.snapshot())
                q.put_nowait(snap)
                self._snapshots += 1
                c.resync = False
                reached += 1
                continue
            try:
                q.put_nowait(frame)
                reached += 1
            except asyncio.QueueFull:
                self._frames_dropped += 1
                c.dropped += 1
                c.resync = True
        return reached
