"""Run a session log through a Navigator, exactly as the daemon did (``uwbnav replay``).

The daemon writes every Navigator call to the log before making it (docs/daemon.md): input
records (``range``, ``heading``, ``button``) are fed, ``tick`` lines are ticks, ``ready`` and
``source`` lines produce the daemon's own announcements through :mod:`uwbnav.daemon.announce`,
``map`` lines reload the map, ``navigate``/``cancel`` lines start and stop trips. Output lines
(``fix``, ``plan``, ``say``, ``status``) are what the daemon produced; they are not fed back, they
are what a replay is compared against. Because the Navigator has no clock of its own, the same
log gives the same outputs, and a log recorded by ``uwbnav run`` gives the spoken instructions the
helmet spoke.

A plain range log (no ``type``, no ticks) also replays: time advances with the records and one
final tick at the last record's time lets the Navigator's timers catch up.

Damaged lines are handled like :mod:`uwbnav.logs.reader` does: a cut-off last line is skipped with
a warning, a malformed line in the middle is skipped and reported with its line number.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uwbnav.daemon.announce import ready_says, source_says
from uwbnav.daemon.mapwatch import content_hash, map_files
from uwbnav.errors import LogFormatError
from uwbnav.logs.reader import iter_objects
from uwbnav.records import Record, Say, record_from_dict

log = logging.getLogger(__name__)

INPUT_TYPES = ("range", "heading", "button")
OUTPUT_TYPES = ("fix", "plan", "say", "status", "session")


@dataclass
class ReplayReport:
    """What a replay read, skipped and produced."""

    lines: int = 0
    inputs: int = 0
    ticks: int = 0
    outputs: int = 0
    skipped: list[str] = field(default_factory=list)
    recorded_says: list[dict[str, Any]] = field(default_factory=list)
    replayed_says: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def says_match(self) -> bool:
        """True when the replay spoke exactly what the log says was spoken."""
        return self.recorded_says == self.replayed_says


def say_event(s: Say) -> dict[str, Any]:
    """The contract's form of a spoken event: ``{"t", "type": "say", "command", "text"}``."""
    return {"t": s.t, "type": "say", "command": s.command, "text": s.text}


def iter_lines(path: str | Path, warn: Callable[[str], None]) -> Iterator[tuple[int, dict[str, Any]]]:
    """``(line number, object)`` for every JSON object line; damaged lines are reported to ``warn``."""
    return iter_objects(path, warn=warn)


def replay(
    paths: Iterable[str | Path],
    navigator: Any,
    *,
    catalog: Any = None,
    lang: str = "en",
    map_loader: Callable[[Path], Any] | None = None,
    report: ReplayReport | None = None,
    warn: Callable[[str], None] | None = None,
    config_sha256: str = "",
    map_sha256: str = "",
) -> Iterator[Record]:
    """Yield every record the Navigator (and the daemon's announcements) produce, in order.

    Like the daemon, a Navigator call that raises is reported (with the log line) and skipped,
    and inputs are fed with non-decreasing ``t`` (a line that goes back in time is clamped, as
    the daemon clamps). ``config_sha256``: the hash of the config used now; a session header
    recorded with another config gives a warning, since the replay may then differ; so does one
    whose ``map_sha256`` differs from ``map_sha256`` (the hash of the map used now). Raises
    :class:`LogFormatError` when no path holds a single usable line.
    """
    rep = report if report is not None else ReplayReport()
    catalog = catalog if catalog is not None else getattr(navigator, "catalog", None)

    def _warn(msg: str) -> None:
        rep.skipped.append(msg)
        if warn:
            warn(msg)

    def _note(msg: str) -> None:
        rep.warnings.append(msg)
        if warn:
            warn(msg)

    def _out(recs: Iterable[Record]) -> Iterator[Record]:
        for r in recs:
            rep.outputs += 1
            if isinstance(r, Say):
                rep.replayed_says.append(say_event(r))
            yield r

    def _call(where: str, fn: Callable[..., Iterable[Record]], *args: Any) -> list[Record]:
        try:
            return list(fn(*args))
        except Exception as e:  # the daemon logs and drops the call; so does its replay
            _note(f"{where}: the navigator failed ({type(e).__name__}: {e}); call skipped as the daemon did")
            return []

    paths = list(paths)
    last_t = -math.inf
    fed_t = -math.inf
    clamped = False
    config_warned = False
    map_warned = False
    for path in paths:
        for lineno, obj in iter_lines(path, _warn):
            rep.lines += 1
            where = f"{path}:{lineno}"
            kind = obj.get("type", "range")
            t = float(obj["t"])
            last_t = max(last_t, t)
            if kind in INPUT_TYPES:
                try:
                    rec = record_from_dict(obj)
                except LogFormatError as e:
                    _warn(f"{where}: {e}; line skipped")
                    continue
                assert rec is not None
                if rec.t < fed_t:
                    if not clamped:
                        _note(f"{where}: time goes back ({rec.t} after {fed_t}); clamped, as the daemon does")
                        clamped = True
                    rec = dataclasses.replace(rec, t=fed_t)
                fed_t = rec.t
                rep.inputs += 1
                yield from _out(_call(where, navigator.feed, rec))
            elif kind == "tick":
                rep.ticks += 1
                yield from _out(_call(where, navigator.tick, t))
            elif kind == "ready":
                yield from _out(ready_says(t, catalog, lang))
            elif kind == "source":
                yield from _out(source_says(obj, str(getattr(navigator, "state", "")), catalog, lang))
            elif kind == "navigate":
                yield from _out(_call(where, navigator.navigate_to, t, str(obj.get("destination", ""))))
            elif kind == "cancel":
                yield from _out(_call(where, navigator.cancel, t))
            elif kind == "map" and obj.get("state") == "reloaded":
                navmap = _load_recorded_map(obj, map_loader, where, rep, warn)
                if navmap is not None:
                    yield from _out(_call(where, navigator.reload_map, t, navmap))
            elif kind == "say":
                rep.recorded_says.append(
                    {"t": t, "type": "say", "command": obj.get("command"), "text": obj.get("text")}
                )
            elif kind == "session":
                recorded = obj.get("config_sha256")
                if config_sha256 and not config_warned and recorded and recorded != config_sha256:
                    config_warned = True
                    _note(
                        f"{where}: recorded with a different config ({obj.get('config', '?')}); "
                        "the replay may differ from the run"
                    )
                recorded = obj.get("map_sha256")
                if map_sha256 and not map_warned and isinstance(recorded, str) and recorded != map_sha256:
                    map_warned = True
                    _note(
                        f"{where}: the map changed since this session was recorded ({obj.get('map', '?')}: "
                        f"sha256 {recorded[:12]} then, {map_sha256[:12]} now); the replay may differ from the run"
                    )
    if rep.lines == 0:
        names = ", ".join(str(p) for p in paths)
        raise LogFormatError(f"{names}: no usable JSON Lines records (is this a session or range log?)")
    if rep.ticks == 0 and math.isfinite(last_t):
        # A log without tick lines (a plain range log): let the timers run up to its end.
        yield from _out(_call("end of log", navigator.tick, last_t))


def _load_recorded_map(
    obj: dict[str, Any],
    loader: Callable[[Path], Any] | None,
    where: str,
    rep: ReplayReport,
    warn: Callable[[str], None] | None,
) -> Any:
    def _w(msg: str) -> None:
        rep.warnings.append(msg)
        if warn:
            warn(msg)

    path = Path(str(obj.get("path", "")))
    if loader is None:
        _w(f"{where}: map reload not replayed (no map loader)")
        return None
    try:
        navmap = loader(path)
    except Exception as e:
        _w(f"{where}: the reloaded map {path} cannot be loaded now ({e}); replay continues on the old map")
        return None
    if obj.get("sha256") and content_hash(map_files(path, navmap)) != obj["sha256"]:
        _w(f"{where}: {path} changed since it was recorded; the replay may differ from the run")
    return navmap
