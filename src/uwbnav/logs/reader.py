"""Read range logs and session logs (JSON Lines).

A range log is a session log whose lines have no ``type`` (docs/formats.md), so one reader serves
both. Damage is handled the way a black box must be: a last line cut off by a crash is skipped
with a warning; a malformed line in the middle is skipped and reported with its line number (or,
with ``strict=True``, raises :class:`LogFormatError`). Nothing readable is dropped.

Bounds: a line longer than :data:`MAX_LINE_BYTES` or a file past :data:`MAX_LOG_BYTES` is bad
input (:class:`LogFormatError` naming the file and line), never read whole: ``/dev/zero`` or a
binary file given by mistake must not eat the Pi's memory. Every reader of range and session
logs (``locate``, ``calibrate``, ``replay``, ``view``, the replay sources) goes through
:func:`iter_objects`, so the bounds hold everywhere.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uwbnav.errors import LogFormatError
from uwbnav.records import Record, record_from_dict

#: Longest line accepted. The longest line the daemon writes is a ``plan`` with its waypoints
#: (a few kB on a 40 m floor); 1 MiB leaves room for any tool's extra keys and still bounds
#: what one line can cost.
MAX_LINE_BYTES = 1 << 20
#: Largest log accepted: ``log.max_file_mb`` rotates parts at 20 MB (2000 MB at most); a range
#: log from another tool is far smaller. Readers that keep every record (``replay``, ``view``)
#: then stay within a few GB even at this bound.
MAX_LOG_BYTES = 2 << 30


@dataclass
class LogReport:
    """What a read skipped, for the caller to print or assert on."""

    path: str
    lines: int = 0
    records: int = 0
    skipped: list[str] = field(default_factory=list)  # "file:line: reason"
    unknown_types: dict[str, int] = field(default_factory=dict)
    truncated_tail: bool = False


def _open_bytes(path: Path):
    try:
        return path.open("rb")
    except FileNotFoundError as e:
        raise LogFormatError(f"{path}: no such log file") from e
    except IsADirectoryError as e:
        raise LogFormatError(f"{path}: is a directory, expected a .jsonl log file") from e
    except PermissionError as e:
        raise LogFormatError(f"{path}: permission denied") from e


def iter_objects(
    path: str | Path,
    *,
    strict: bool = False,
    report: LogReport | None = None,
    warn: Callable[[str], None] | None = None,
    convert: Callable[[dict[str, Any]], Any] | None = None,
    max_line_bytes: int = MAX_LINE_BYTES,
    max_bytes: int = MAX_LOG_BYTES,
) -> Iterator[tuple[int, Any]]:
    """Yield ``(line number, object)`` for every good line of a JSON Lines log.

    A line is good when it is a JSON object with a finite number ``t`` and, when ``convert`` is
    given, ``convert(obj)`` does not raise :class:`LogFormatError`; ``convert``'s result is yielded
    instead of the dict (``None`` results are counted as unknown types and skipped). A damaged
    line is held back one step: if it turns out to be the last line it is reported as a cut-off
    tail, otherwise as a skipped line (or raised, with ``strict``).

    Raises :class:`LogFormatError` (``file:line: ...``) for a line longer than
    ``max_line_bytes`` or a file longer than ``max_bytes``; both are read in bounded pieces.
    """
    p = Path(path)
    rep = report if report is not None else LogReport(str(p))
    with _open_bytes(p) as fh:
        pending: tuple[int, str] | None = None  # hold one bad line back: it may be the tail
        total = 0
        lineno = 0
        while True:
            # readline with a limit: a "line" without an end (/dev/zero, a binary file) is cut
            # at the limit instead of being read whole.
            try:
                chunk = fh.readline(max_line_bytes + 1)
            except OSError as e:
                raise LogFormatError(f"{p}:{lineno + 1}: cannot read ({e.strerror or e})") from e
            if not chunk:
                break
            lineno += 1
            total += len(chunk)
            if len(chunk) > max_line_bytes:
                raise LogFormatError(
                    f"{p}:{lineno}: line longer than {max_line_bytes} bytes; not a JSON Lines log?"
                )
            if total > max_bytes:
                raise LogFormatError(
                    f"{p}:{lineno}: log larger than {max_bytes} bytes; split it (rotated session "
                    "parts can be given one after another)"
                )
            raw = chunk.decode("utf-8", errors="replace")
            rep.lines = lineno
            if pending is not None:
                _skip(rep, p, *pending, strict=strict, warn=warn)
                pending = None
            line = raw.strip()
            if not line:
                continue
            try:
                obj = json.loads(line)
            except RecursionError:  # [[[[... nested deeper than the parser's stack
                pending = (lineno, "not valid JSON (nested too deeply)")
                continue
            except ValueError as e:  # JSONDecodeError, or an integer too long to convert
                ended = raw.endswith("\n")
                why = e.msg if isinstance(e, json.JSONDecodeError) else str(e).split(";")[0]
                pending = (lineno, f"not valid JSON ({why})" + ("" if ended else " [no newline]"))
                continue
            if not isinstance(obj, dict):
                pending = (lineno, "not a JSON object")
                continue
            t = obj.get("t")
            if isinstance(t, bool) or not isinstance(t, int | float) or not _finite(t):
                pending = (lineno, "time 't' is missing or not a finite number")
                continue
            item: Any = obj
            if convert is not None:
                try:
                    item = convert(obj)
                except LogFormatError as e:
                    pending = (lineno, str(e))
                    continue
                if item is None:
                    kind = str(obj.get("type"))
                    rep.unknown_types[kind] = rep.unknown_types.get(kind, 0) + 1
                    continue
            rep.records += 1
            yield lineno, item
        if pending is not None:
            lineno, reason = pending
            rep.truncated_tail = True
            msg = f"{p}:{lineno}: last line is cut off or damaged ({reason}); skipped"
            rep.skipped.append(msg)
            if warn:
                warn(msg)


def iter_log(
    path: str | Path,
    *,
    strict: bool = False,
    report: LogReport | None = None,
    warn: Callable[[str], None] | None = None,
) -> Iterator[Record]:
    """Yield the records of a log file in file order (lines of unknown ``type`` are counted, not
    yielded). ``warn`` receives one human-readable line per skipped line; ``report`` collects counts.
    """
    for _, rec in iter_objects(path, strict=strict, report=report, warn=warn, convert=record_from_dict):
        yield rec


def _finite(v: int | float) -> bool:
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer too large for a float is no time either
        return False


def _skip(rep: LogReport, p: Path, lineno: int, reason: str, *, strict: bool, warn) -> None:
    msg = f"{p}:{lineno}: {reason}; line skipped"
    if strict:
        raise LogFormatError(msg)
    rep.skipped.append(msg)
    if warn:
        warn(msg)


def read_log(
    path: str | Path, *, strict: bool = False, warn: Callable[[str], None] | None = None
) -> tuple[list[Record], LogReport]:
    """Read a whole log into memory; returns the records and the report of what was skipped."""
    rep = LogReport(str(path))
    recs = list(iter_log(path, strict=strict, report=rep, warn=warn))
    return recs, rep
