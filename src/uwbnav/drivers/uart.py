"""UWB ranges from a UART bridge (pyserial): arduino-dw1000 lines, DWM1001 ``lec`` CSV or TLV.

``port`` is anything ``serial.serial_for_url`` accepts (``/dev/serial0``, ``/dev/serial/by-id/…``,
``loop://``, ``socket://host:port``, a pty). The blocking port lives in one reader thread, so the
asyncio loop never blocks; records cross into the loop with ``call_soon_threadsafe``.

Opening a USB-serial port usually resets an Arduino/ESP32, so boot text and half lines are
expected: anything that is not a complete range is skipped and counted (``skipped_lines``). When
the port disappears (cable pulled, USB re-enumeration) it is reopened with capped exponential
backoff while ``health.state`` is ``"lost"``. Wire ids (short addresses) are mapped to anchor ids
through ``anchor_map``; an unknown id is logged once and counted (``unknown_id``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import threading
import time
from collections.abc import AsyncIterator, Mapping, Sequence
from typing import Any

from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.drivers.formats.arduino import parse_arduino_line
from uwbnav.drivers.formats.lec import parse_lec_line
from uwbnav.drivers.formats.tlv import LOC_GET_REQUEST, TlvError, frame_length, parse_loc_get
from uwbnav.drivers.formats.wire import WireRange, normalise_wire_id
from uwbnav.errors import ConfigError, DeviceError
from uwbnav.records import Range

log = logging.getLogger(__name__)

FORMATS = ("arduino", "dwm1001-shell", "dwm1001-tlv")

#: Reopen delays grow 0.5, 1, 2, 4 … s up to this cap: quick recovery from a USB hiccup, no
#: busy loop while a cable is out for minutes.
MAX_BACKOFF_S = 10.0
_FIRST_BACKOFF_S = 0.5
#: Serial read timeout: how quickly the reader thread notices close().
_READ_TIMEOUT_S = 0.2
#: A line longer than this is garbage (a lost newline), not a range.
_MAX_LINE = 512
#: dwm_loc_get poll period: PANS' default update rate is 10 Hz.
TLV_POLL_S = 0.1
#: Bytes of a pending TLV reply after which it is discarded as broken.
_MAX_TLV = 512
#: This many TLV polls in a row without a usable reply, or text lines in a row without a range,
#: mark the source degraded: the port is open but the device speaks something else (wrong
#: ``uwb.backend`` or baud rate, a DWM1001 left in shell mode, anchors out of reach).
_SILENT_POLLS = 10
_SILENT_LINES = 50
#: The host's anchor list (``uwb.anchor_select = "map"``) goes to the bridge at most this
#: often, and only when it changed (docs/positioning.md, "What the product assumes about the
#: bridge firmware").
ANCHOR_REQUEST_MIN_S = 0.25


def anchors_line(wire_ids: Sequence[str]) -> bytes:
    """The bridge command ``anchors <short>,<short>,…\n`` (normalised hex short addresses)."""
    return ("anchors " + ",".join(wire_ids) + "\n").encode("ascii")


class UartRangeSource(RecordSource):
    """Async source of :class:`~uwbnav.records.Range` records from a UART UWB bridge."""

    backend = "uart"

    def __init__(
        self,
        port: str,
        *,
        fmt: str = "arduino",
        baudrate: int = 115200,
        anchor_map: Mapping[str, str] | None = None,
        clock: Clock = time.monotonic,
        poll_s: float = TLV_POLL_S,
        first_backoff_s: float = _FIRST_BACKOFF_S,
    ) -> None:
        super().__init__(clock=clock)
        if fmt not in FORMATS:
            raise ConfigError(f"unknown UWB UART format {fmt!r}; choose from {', '.join(FORMATS)}")
        self.port = port
        self.fmt = fmt
        self.baudrate = baudrate
        self.poll_s = poll_s
        self.first_backoff_s = first_backoff_s
        self.anchor_map = (
            {normalise_wire_id(k): str(v) for k, v in anchor_map.items()} if anchor_map is not None else None
        )
        self._unknown_seen: set[str] = set()
        self._misses = 0  # polls or lines in a row that gave no range
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._queue: asyncio.Queue[Range | BaseException | None] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        # Anchor requests: written by the reader thread, which owns the port.
        self._req_lock = threading.Lock()
        self._req_pending: bytes | None = None
        self._req_last: bytes | None = None
        self._req_last_t = -math.inf
        self._wire_of = {v: k for k, v in self.anchor_map.items()} if self.anchor_map is not None else None

    # ---- anchor choice (the bridge option) -----------------------------------------------------
    def request_anchors(self, anchor_ids: Sequence[str]) -> bool:
        """Ask the bridge to range with these anchors (best first); True when a line was queued.

        Only the ``arduino`` format has the option (our bridge sketch reads ``anchors
        <short>,…\n`` on its serial input; stock firmware ignores it); DWM1001 PANS picks its
        anchors itself, so nothing is sent. Anchor ids are mapped back to wire short addresses
        through ``anchor_map`` (ids without one are left out; without a map the id is the wire
        id). A line goes out only when it differs from the last one, and at most every
        :data:`ANCHOR_REQUEST_MIN_S`; after a reopen (the bridge reset) the last one is sent again.
        """
        if self.fmt != "arduino":
            return False
        wires: list[str] = []
        for a in anchor_ids:
            w = self._wire_of.get(str(a)) if self._wire_of is not None else normalise_wire_id(str(a))
            if w and w not in wires:
                wires.append(w)
        if not wires:
            return False
        line = anchors_line(wires)
        now = self.clock()
        with self._req_lock:
            if line == self._req_last or now - self._req_last_t < ANCHOR_REQUEST_MIN_S:
                return False
            self._req_pending = line
            self._req_last = line
            self._req_last_t = now
        self.health.count("anchor_requests")
        return True

    def _send_request(self, ser: Any) -> None:
        """Write a queued anchor request (reader thread)."""
        with self._req_lock:
            line, self._req_pending = self._req_pending, None
        if line is not None:
            ser.write(line)

    # ---- asyncio side ------------------------------------------------------------------------
    async def records(self) -> AsyncIterator[Range]:  # type: ignore[override]
        """Yield ranges until :meth:`close`."""
        self._loop = asyncio.get_running_loop()
        self._queue = asyncio.Queue()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"uart-{self.port}", daemon=True)
        self._thread.start()
        try:
            while True:
                item = await self._queue.get()
                if item is None:
                    return
                if isinstance(item, BaseException):
                    raise item
                yield item
        finally:
            self._stop.set()

    async def close(self) -> None:
        """Stop the reader thread and release the port; idempotent."""
        self._stop.set()
        t = self._thread
        if t is not None and t.is_alive():
            await asyncio.get_running_loop().run_in_executor(None, t.join, 2.0)
        self._thread = None
        await super().close()

    def _emit(self, item: Range | BaseException | None) -> None:
        loop, q = self._loop, self._queue
        if loop is None or q is None:
            return
        with contextlib.suppress(RuntimeError):  # the loop closed under us: nobody is listening
            loop.call_soon_threadsafe(q.put_nowait, item)

    # ---- reader thread -----------------------------------------------------------------------
    def _open(self) -> Any:
        import serial  # lazily: hardware library

        return serial.serial_for_url(self.port, baudrate=self.baudrate, timeout=_READ_TIMEOUT_S)

    def _run(self) -> None:
        import serial

        backoff = self.first_backoff_s
        try:
            while not self._stop.is_set():
                try:
                    ser = self._open()
                except (serial.SerialException, OSError, ValueError) as e:
                    if isinstance(e, ValueError) and not isinstance(e, serial.SerialException):
                        self._emit(DeviceError(f"UWB UART {self.port!r}: bad port or settings ({e})"))
                        return
                    self._lost(f"cannot open {self.port}: {e}", backoff)
                    self._stop.wait(backoff)
                    backoff = min(backoff * 2.0, MAX_BACKOFF_S)
                    continue
                backoff = self.first_backoff_s
                self._misses = 0
                self.health.state = "ok"
                self.health.detail = f"{self.port} open ({self.fmt})"
                try:
                    if self.fmt == "dwm1001-tlv":
                        self._read_tlv(ser)
                    else:
                        self._read_lines(ser)
                except (serial.SerialException, OSError) as e:
                    self._lost(f"{self.port} vanished: {e}", backoff)
                    self._stop.wait(backoff)
                finally:
                    with contextlib.suppress(Exception):
                        ser.close()
        except Exception as e:  # a bug must not end the ranges silently: say so, then stop
            log.exception("UWB UART: reader thread failed")
            self.health.state = "error"
            self.health.detail = f"{self.port}: reader failed ({type(e).__name__}: {e})"
            self._emit(DeviceError(f"UWB UART {self.port}: reader failed ({type(e).__name__}: {e})"))
        finally:
            self._emit(None)

    def _lost(self, detail: str, retry_s: float) -> None:
        if self.health.state != "lost":
            log.warning("UWB UART: %s; retrying with backoff up to %.0f s", detail, MAX_BACKOFF_S)
        self.health.state = "lost"
        self.health.detail = f"{detail}; retrying in {retry_s:g} s"
        self.health.count("reconnects")

    def _miss(self, limit: int, what: str) -> None:
        """Count one poll/line without a range; after ``limit`` in a row the source is degraded."""
        self._misses += 1
        if self._misses >= limit and self.health.state == "ok":
            self.health.state = "degraded"
            self.health.detail = (
                f"{self.port} open but {self._misses} {what} in a row gave no range: check uwb.backend "
                f"(format {self.fmt}) and the baud rate ({self.baudrate}), and that the anchors are powered"
            )
            log.warning("UWB UART: %s", self.health.detail)

    def _hit(self) -> None:
        self._misses = 0
        if self.health.state == "degraded":
            self.health.state = "ok"
            self.health.detail = f"{self.port} open ({self.fmt})"

    def _read_lines(self, ser: Any) -> None:
        buf = bytearray()
        first = True  # the first line after opening is usually cut
        with self._req_lock:
            # Opening the port resets an Arduino: its list is gone, so the last one goes again.
            if self._req_pending is None and self._req_last is not None:
                self._req_pending = self._req_last
        while not self._stop.is_set():
            self._send_request(ser)
            chunk = ser.read(ser.in_waiting or 1)
            if not chunk:
                continue
            buf.extend(chunk)
            while True:
                nl = buf.find(b"\n")
                if nl < 0:
                    if len(buf) > _MAX_LINE:
                        self.health.count("skipped_lines")
                        self._miss(_SILENT_LINES, "lines")
                        buf.clear()
                    break
                raw = bytes(buf[:nl])
                del buf[: nl + 1]
                self._line(raw.decode("ascii", errors="replace"), first)
                first = False

    def _line(self, text: str, first: bool) -> None:
        self.health.count("lines")
        text = text.strip()
        if not text:
            return
        if self.fmt == "arduino":
            w = parse_arduino_line(text)
            wires = [w] if w is not None else None
        else:
            wires = parse_lec_line(text)
        if wires is None:
            self.health.count("skipped_lines")
            self._miss(_SILENT_LINES, "lines")
            if not first:
                log.debug("UWB UART: skipped line %r", text[:80])
            return
        self._hit()
        t = self.clock()
        for w in wires:
            self._range(t, w)

    def _read_tlv(self, ser: Any) -> None:
        while not self._stop.is_set():
            ser.reset_input_buffer()
            ser.write(LOC_GET_REQUEST)  # one write: a gap > ~0.8 ms would end the frame
            buf = bytearray()
            deadline = time.monotonic() + max(self.poll_s, 0.05) * 5
            while not self._stop.is_set() and time.monotonic() < deadline:
                chunk = ser.read(ser.in_waiting or 1)
                if chunk:
                    buf.extend(chunk)
                n = frame_length(bytes(buf))
                if n is not None:
                    self._tlv_frame(bytes(buf[:n]))
                    break
                if len(buf) > _MAX_TLV:
                    break
            else:
                if not self._stop.is_set():
                    self.health.count("tlv_timeouts")
                    self._miss(_SILENT_POLLS, "dwm_loc_get polls")
            self._stop.wait(self.poll_s)

    def _tlv_frame(self, frame: bytes) -> None:
        try:
            wires = parse_loc_get(frame)
        except TlvError as e:
            self.health.count("tlv_errors")
            self._miss(_SILENT_POLLS, "dwm_loc_get polls")
            log.debug("UWB TLV: %s", e)
            return
        self._hit()
        t = self.clock()
        for w in wires:
            self._range(t, w)

    def _range(self, t: float, w: WireRange) -> None:
        anchor = w.wire_id
        if self.anchor_map is not None:
            mapped = self.anchor_map.get(w.wire_id)
            if mapped is None:
                self.health.count("unknown_id")
                if w.wire_id not in self._unknown_seen:
                    self._unknown_seen.add(w.wire_id)
                    log.warning(
                        "UWB UART: anchor id %s is not in the anchor map (%s); its ranges are ignored",
                        w.wire_id,
                        ", ".join(sorted(self.anchor_map)) or "empty",
                    )
                return
            anchor = mapped
        self.health.count("ranges")
        self._emit(
            Range(
                t=t,
                anchor=anchor,
                range_m=w.range_m,
                rssi_dbm=w.rssi_dbm,
                fp_power_dbm=w.fp_power_dbm,
                quality=w.quality,
            )
        )
