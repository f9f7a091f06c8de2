"""The session recorder: the daemon's black box, one JSON line per record (docs/formats.md).

Every input record (range, heading, button) and every output record (fix, plan, say, status),
plus the daemon's own control lines (``session``, ``tick``, ``source``, ``map``, ...; see
docs/daemon.md) go to ``<log_dir>/session-<UTC start time>-<part>.jsonl`` in the order the daemon
handled them, which is what lets ``uwbnav replay`` reproduce a run exactly.

Durability: the file is line-buffered (each line reaches the kernel when written) and
:meth:`SessionRecorder.sync` fsyncs it; the daemon calls it at least once a second, so a crash
loses nothing and a power cut at most the last second. A part that grows past ``max_file_bytes``
is closed and the next one opened; after each rotation the oldest session files in the
directory are deleted until the directory holds at most ``max_total_bytes``.

A write error (full or removed SD card, EMFILE while something else holds every descriptor) is
logged once and never stops guidance, and the black box does not give up on it either: lines
are kept in memory (at most :data:`MAX_PENDING_LINES`, ~a minute of a busy session) and the
recorder tries to open a new part with capped backoff (:data:`RETRY_MIN_S` doubling to
:data:`RETRY_MAX_S`). When it succeeds the kept lines are written first, after a ``log`` line
saying what happened (``{"type": "log", "state": "resumed", "error", "kept", "dropped",
"dropped_from_t", "dropped_to_t"}``); lines that did not fit are counted in ``dropped``, never
silently lost.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import errno
import json
import logging
import os
import time
from collections import deque
from pathlib import Path
from typing import Any

from uwbnav.records import Record

log = logging.getLogger(__name__)

#: ~1 h of a busy helmet session (ranges, headings, fixes, ticks: ~5 kB/s).
MAX_FILE_BYTES = 20_000_000
#: About a day of walking; a 16 GB card never fills up with logs.
MAX_TOTAL_BYTES = 500_000_000
#: The requirement: a power cut loses at most the last second.
FSYNC_INTERVAL_S = 1.0
#: Lines kept in memory while the file cannot be written: ~60 s of a busy helmet (~150 lines/s,
#: ~100 bytes each: ~1 MB), long enough for a descriptor flood to be cut off or a card to be
#: reseated, bounded so an outage that lasts cannot grow the daemon.
MAX_PENDING_LINES = 10_000
#: Reopen attempts after a write error: soon (EMFILE clears as fast as the flood is cut off),
#: then every few seconds (an open() on a dead card is cheap).
RETRY_MIN_S = 0.5
RETRY_MAX_S = 5.0

PREFIX = "session-"
SUFFIX = ".jsonl"


def session_stem(started: dt.datetime) -> str:
    """``session-20250101T120000Z``: the start time in UTC, sortable as text."""
    return PREFIX + started.astimezone(dt.UTC).strftime("%Y%m%dT%H%M%SZ")


def dumps(obj: dict[str, Any]) -> str:
    """One compact JSON line (UTF-8 text kept as is, so Vietnamese prompts stay readable).

    A value JSON has no type for (a numpy scalar from a driver, a Path) is converted rather than
    raised on: one odd field must never cost the line, let alone the source that produced it.
    """
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False, default=json_default)


def json_default(o: Any) -> Any:
    """A JSON value for what :mod:`json` has no type for: the session log's and the status page's one.

    numpy scalars and arrays become numbers and lists, sets sorted lists, anything else its text.
    """
    item = getattr(o, "item", None)  # numpy scalars and 0-d arrays
    if callable(item):
        with contextlib.suppress(Exception):
            return item()
    tolist = getattr(o, "tolist", None)  # numpy arrays
    if callable(tolist):
        with contextlib.suppress(Exception):
            return tolist()
    if isinstance(o, set | frozenset):
        return sorted(o, key=str)
    return str(o)


class SessionRecorder:
    """Writes one daemon run's session log, rotating and capping disk use.

    ``header`` goes into the first line of every part (``{"type": "session", ...}``), so each
    part says which config and map produced it.
    """

    def __init__(
        self,
        log_dir: str | Path,
        *,
        max_file_bytes: int = MAX_FILE_BYTES,
        max_total_bytes: int = MAX_TOTAL_BYTES,
        fsync_interval_s: float = FSYNC_INTERVAL_S,
        started: dt.datetime | None = None,
        header: dict[str, Any] | None = None,
    ) -> None:
        self.log_dir = Path(log_dir)
        self.max_file_bytes = int(max_file_bytes)
        self.max_total_bytes = int(max_total_bytes)
        self.fsync_interval_s = float(fsync_interval_s)
        self.started = started or dt.datetime.now(dt.UTC)
        self.header = dict(header or {})
        self.paths: list[Path] = []
        self.lines = 0
        self.dropped = 0
        self.deleted: list[Path] = []
        self._fh: Any = None
        self._size = 0
        self._dirty = False
        self._last_sync = time.monotonic()
        self._last_t = 0.0
        self._failed = False
        self.max_pending_lines = MAX_PENDING_LINES
        self._pending: deque[str] = deque()  # lines waiting for the file to come back
        self._error = ""
        self._retry_at = 0.0
        self._retry_s = RETRY_MIN_S
        self._dropped_t: tuple[float, float] | None = None  # t range of the dropped lines
        self.reopened = 0
        self._stem = session_stem(self.started)
        try:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            self._stem = self._unique_stem(self._stem)
            self._open_part()
        except OSError as e:
            # A read-only or missing card must not keep the helmet from guiding: run without
            # the black box, and say so loudly (``uwbnav check`` reports it too).
            self._failed = True
            self._fh = None
            self._error = _errname(e)
            self._retry_at = time.monotonic() + self._retry_s
            log.error(
                "session log directory %s is not writable (%s); running WITHOUT a session log "
                "(keeping up to %d lines in memory and retrying)",
                self.log_dir,
                e.strerror or e,
                self.max_pending_lines,
            )
        else:
            self.enforce_cap()

    @property
    def path(self) -> Path | None:
        """The part being written now (None when the log directory could not be written)."""
        return self.paths[-1] if self.paths else None

    @property
    def enabled(self) -> bool:
        """True while lines are reaching a file."""
        return self._fh is not None

    def _unique_stem(self, stem: str) -> str:
        n, out = 1, stem
        while any(self.log_dir.glob(out + "-*" + SUFFIX)):  # two starts within one second
            n += 1
            out = f"{stem}_{n}"
        return out

    def _open_part(self) -> None:
        p = self.log_dir / f"{self._stem}-{len(self.paths):03d}{SUFFIX}"
        self._fh = p.open("x", encoding="utf-8", buffering=1)  # line-buffered text
        self.paths.append(p)
        self._size = 0
        _fsync_dir(self.log_dir)  # the new name itself must survive a power cut
        head = {
            "t": self._last_t,
            "type": "session",
            "part": len(self.paths) - 1,
            "started_utc": self.started.astimezone(dt.UTC).isoformat(),
            **self.header,
        }
        self._write_text(dumps(head))

    def write(self, rec: Record) -> None:
        """Append one record."""
        self.write_line(rec.to_dict())

    def write_line(self, obj: dict[str, Any]) -> None:
        """Append one JSON object (a record's dict or a control line with ``t`` and ``type``)."""
        t = obj.get("t")
        if isinstance(t, int | float):
            self._last_t = float(t)
        self._write_text(dumps(obj))
        if self._size >= self.max_file_bytes:
            self.rotate()

    @property
    def pending(self) -> int:
        """Lines kept in memory, waiting for the file to be writable again."""
        return len(self._pending)

    def _write_text(self, line: str) -> None:
        if self._fh is None:
            if self._failed and time.monotonic() >= self._retry_at:
                self._reopen()
            if self._fh is None:
                self._keep(line)
                return
        if not self._raw_write(line):
            self._keep(line)

    def _raw_write(self, line: str) -> bool:
        data = line + "\n"
        try:
            self._fh.write(data)
        except OSError as e:
            self._fail(e)
            return False
        self._size += len(data.encode("utf-8"))
        self.lines += 1
        self._dirty = True
        return True

    def _keep(self, line: str) -> None:
        if not self._failed:  # closed on purpose (after close()): nothing to wait for
            self.dropped += 1
            return
        if len(self._pending) < self.max_pending_lines:
            self._pending.append(line)
            return
        self.dropped += 1
        t = _t_of(line)
        if t is not None:
            lo = self._dropped_t[0] if self._dropped_t else t
            self._dropped_t = (lo, t)

    def _fail(self, e: OSError) -> None:
        if not self._failed:
            log.error(
                "session log %s: write failed (%s); keeping up to %d lines in memory and reopening "
                "the log as soon as it can be written",
                self.path,
                e.strerror or e,
                self.max_pending_lines,
            )
            self._error = _errname(e)
            self._retry_s = RETRY_MIN_S
        self._failed = True
        self._retry_at = time.monotonic() + self._retry_s
        self._retry_s = min(RETRY_MAX_S, self._retry_s * 2)
        if self._fh is not None:
            with contextlib.suppress(OSError):
                self._fh.close()
        self._fh = None

    def _reopen(self) -> None:
        """Start a new part after a write error and write what was kept; on failure try later."""
        try:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            if not self.paths:
                self._stem = self._unique_stem(self._stem)
            self._failed = False  # _open_part writes the header through _write_text
            self._open_part()
        except OSError as e:
            self._fh = None
            self._failed = True
            self._retry_at = time.monotonic() + self._retry_s
            self._retry_s = min(RETRY_MAX_S, self._retry_s * 2)
            log.debug("session log still not writable: %s", e)
            return
        if self._fh is None:  # the header write failed: _fail has scheduled the next try
            return
        kept, dropped, span = len(self._pending), self.dropped, self._dropped_t
        note: dict[str, Any] = {
            "t": self._last_t,
            "type": "log",
            "state": "resumed",
            "error": self._error,
            "kept": kept,
            "dropped": dropped,
        }
        if span is not None:
            note["dropped_from_t"], note["dropped_to_t"] = span
        if not self._raw_write(dumps(note)):
            return
        while self._pending:
            if not self._raw_write(self._pending[0]):  # failed again: the rest stays kept, in order
                return
            self._pending.popleft()
        self.reopened += 1
        self._retry_s = RETRY_MIN_S
        self._dropped_t = None
        log.warning(
            "session log resumed in %s after %s: %d kept lines written, %d lines lost in all",
            self.path,
            self._error,
            kept,
            dropped,
        )
        self.enforce_cap()

    def rotate(self) -> None:
        """Close this part and start the next one, then enforce the disk cap."""
        self.sync()
        if self._fh is None:
            return  # already failed: nothing to rotate
        try:
            self._fh.close()
        except OSError as e:
            self._fail(e)
            return
        self._fh = None
        try:
            self._open_part()
        except OSError as e:
            self._fail(e)
            return
        self.enforce_cap()

    def sync(self) -> None:
        """Flush and fsync the current part (a blocking syscall: ~ms on an SD card)."""
        self._last_sync = time.monotonic()
        if self._fh is None or not self._dirty:
            return
        try:
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as e:
            self._fail(e)
            return
        self._dirty = False

    def begin_sync(self) -> int | None:
        """Flush to the kernel and return a duplicate fd to fsync off the event loop, or None.

        The daemon fsyncs in a worker thread (an SD card can take tens of ms) while it keeps
        writing; the duplicate stays valid even if the part is rotated meanwhile. Pass it to
        :meth:`finish_sync`, which closes it.
        """
        self._last_sync = time.monotonic()
        if self._fh is None or not self._dirty:
            return None
        try:
            self._fh.flush()
            fd = os.dup(self._fh.fileno())
        except OSError as e:
            self._fail(e)
            return None
        self._dirty = False
        return fd

    @staticmethod
    def finish_sync(fd: int) -> None:
        """fsync and close a descriptor from :meth:`begin_sync` (safe in any thread)."""
        try:
            os.fsync(fd)
        except OSError as e:
            log.warning("session log fsync failed: %s", e)
        finally:
            os.close(fd)

    def enforce_cap(self) -> None:
        """Delete the oldest session files until the directory holds at most ``max_total_bytes``."""
        files = []
        for p in self.log_dir.glob(PREFIX + "*" + SUFFIX):
            try:
                st = p.stat()
            except OSError:
                continue
            files.append((p.name, st.st_size, p))  # names sort by start time, then part
        total = sum(size for _n, size, _p in files)
        current = set(self.paths[-1:])
        for _name, size, p in sorted(files):
            if total <= self.max_total_bytes:
                break
            if p in current:
                continue
            try:
                p.unlink()
            except OSError as e:
                log.warning("cannot delete old session log %s: %s", p, e)
                continue
            total -= size
            self.deleted.append(p)
            log.info("deleted old session log %s (disk cap %d bytes)", p, self.max_total_bytes)

    def close(self) -> None:
        """Fsync and close; idempotent. A last reopen attempt first, if lines are still kept."""
        if self._fh is None and self._failed and self._pending:
            self._reopen()
        if self._fh is None:
            if self._pending:
                log.error("session log: %d kept lines could not be written at close", len(self._pending))
                self.dropped += len(self._pending)
                self._pending.clear()
            self._failed = False
            return
        self.sync()
        try:
            self._fh.close()
        except OSError as e:
            log.warning("closing session log %s: %s", self.path, e)
        self._fh = None
        self._failed = False

    def __enter__(self) -> SessionRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _errname(e: OSError) -> str:
    return errno.errorcode.get(e.errno or 0, "") or str(e.strerror or e)


def _t_of(line: str) -> float | None:
    # Only for the dropped-lines note: every line starts with {"t":<number>, as dumps() writes it.
    head = line[:40]
    if head.startswith('{"t":'):
        num = head[5:].split(",", 1)[0]
        try:
            return float(num)
        except ValueError:
            return None
    return None


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
