"""Read range logs and session logs (JSON Lines).

A range log is a session log whose lines have no ``type`` (CONTRACTS.md), so one reader serves
both. Damage is handled the way a black box must be: a last line cut off by a crash is skipped
with a warning; a malformed line in the middle is skipped and reported with its line number (or,
with ``strict=True``, raises :class:`LogFormatError`). Nothing readable is dropped.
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


@dataclass
class LogReport:
    """What a read skipped, for the caller to print or assert on."""

    path: str
    lines: int = 0
    records: int = 0
    skipped: list[str] = field(default_factory=list)  # "file:line: reason"
    unknown_types: dict[str, int] = field(default_factory=dict)
    truncated_tail: bool = False


def _open_text(path: Path):
    try:
        return path.open("r", encoding="utf-8", errors="replace")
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
) -> Iterator[tuple[int, Any]]:
    """Yield ``(line number, object)`` for every good line of a JSON Lines log.

    A line is good when it is a JSON object with a finite number ``t`` and, when ``convert`` is
    given, ``convert(obj)`` does not raise :class:`LogFormatError`; ``convert``'s result is yielded
    instead of the dict (``None`` results are counted as unknown types and skipped). A damaged
    line is held back one step: if it turns out to be the last line it is reported as a cut-off
    tail, otherwise as a skipped line (or raised, with ``strict``).
    """
    p = Path(path)
    rep = report if report is not None else LogReport(str(p))
    with _open_text(p) as fh:
        pending: tuple[int, str] | None = None  # hold one bad line back: it may be the tail
        for lineno, raw in enumerate(fh, start=1):
            rep.lines = lineno
            if pending is not None:
                _skip(rep, p, *pending, strict=strict, warn=warn)
                pending = None
            line = raw.strip()
            if not line:
                continue
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as e:
                ended = raw.endswith("\n")
                pending = (lineno, f"not valid JSON ({e.msg})" + ("" if ended else " [no newline]"))
                continue
            if not isinstance(obj, dict):
                pending = (lineno, "not a JSON object")
                continue
            t = obj.get("t")
            if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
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
