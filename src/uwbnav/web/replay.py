"""Serve a recorded session in the status page (``uwbnav view``).

The page plays the session itself (play/pause/seek/speed) through the same reducer that consumes
the live stream, so the server only hands over the records once (``/api/session``) and the map.
Nothing is simulated or recomputed here: what is shown is exactly what the log says happened.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uwbnav.errors import LogFormatError
from uwbnav.logs import LogReport, iter_objects
from uwbnav.records import Status, record_from_dict
from uwbnav.web.hub import StatusHub
from uwbnav.web.payload import navmap_payload
from uwbnav.web.server import StatusServer

#: A browser copes with a few hundred thousand small records (an hour at 40 ranges/s is ~150 k);
#: beyond this the page would stall, so the tail is cut with a warning instead.
MAX_SESSION_RECORDS = 500_000


def control_status(obj: dict[str, Any]) -> dict[str, Any] | None:
    """The status record the live page got for one of the daemon's control lines, or ``None``.

    Live, the daemon publishes a source going silent, failing or coming back as
    ``Status("source:<name>", state)`` and a rejected map as ``Status("map", "rejected")``, but it
    logs them as ``source`` / ``map`` lines; replay turns them back so both pages show the same.
    """
    kind = obj.get("type")
    if kind == "source":
        source, state = f"source:{obj.get('source')}", obj.get("state")
    elif kind == "map":
        source, state = "map", obj.get("state")
    else:
        return None
    detail = obj.get("detail", obj.get("reason", ""))
    return Status(float(obj["t"]), source, str(state), "" if detail is None else str(detail)).to_dict()


def _session_record(obj: dict[str, Any]) -> dict[str, Any] | None:
    rec = record_from_dict(obj)
    if rec is not None:
        return rec.to_dict()
    return control_status(obj)


def load_session(path: str | Path, *, warn: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """The records of a session log as dicts, in file order; damaged lines are skipped with ``warn``.

    The daemon's ``source`` and ``map`` lines become the ``status`` records the live page showed
    (:func:`control_status`); other lines of unknown type (``tick``, ``ready``, ...) are left out.

    :raises LogFormatError: the file cannot be read or holds no usable record.
    """
    report = LogReport(str(path))
    out: list[dict[str, Any]] = []
    for _, rec in iter_objects(path, report=report, warn=warn, convert=_session_record):
        if len(out) >= MAX_SESSION_RECORDS:
            if warn:
                warn(f"{path}: more than {MAX_SESSION_RECORDS} records; the rest is not shown")
            break
        out.append(rec)
    if not out:
        raise LogFormatError(f"{path}: no usable records ({report.lines} lines read)")
    return out


def load_map_info(
    map_path: str | Path | None = None, *, heading_offset_deg: float = 0.0, planning: Any = None
) -> tuple[dict[str, Any], str]:
    """The page's map payload from a map file, with the zone the daemon's planner keeps out of.

    The shaded zone is :func:`uwbnav.planning.inflation.walker_grid`'s lethal zone, the one the
    live page draws (the planner's ``inflated``). ``planning`` (a
    :class:`~uwbnav.planning.PlanningParams`, default the defaults) and
    ``heading_offset_deg`` are the values the daemon ran with: the caller reads them from its
    config. Returns ``(payload, description)``; without a map the payload is empty and the page
    fits its view to the recorded track. :raises MapError: naming the file.
    """
    if map_path is None:
        return {}, "no map"
    from uwbnav.planning.inflation import walker_grid
    from uwbnav.planning.mapfile import load_map
    from uwbnav.planning.params import PlanningParams

    navmap = load_map(map_path)
    params = planning if planning is not None else PlanningParams()
    # The zone the live page draws: the planner's own (RoutePlanner.inflated is this function's).
    inflated = walker_grid(navmap.grid, navmap.resolution_m, params).inflated
    return navmap_payload(navmap, inflated, heading_offset_deg=heading_offset_deg), str(map_path)


async def serve_session(
    records: list[dict[str, Any]],
    map_info: dict[str, Any],
    *,
    host: str = "127.0.0.1",
    port: int = 8766,
    token: str | None = None,
    allow_remote: bool = False,
    on_ready: Callable[[StatusServer], None] | None = None,
    stop: asyncio.Event | None = None,
) -> None:
    """Serve ``records`` for replay until ``stop`` is set or SIGINT/SIGTERM arrives."""
    server = StatusServer(
        StatusHub(),
        map_info,
        host=host,
        port=port,
        token=token,
        allow_remote=allow_remote,
        session=records,
        names={"host": "--host", "port": "--port", "token": "--token", "allow_remote": "--allow-remote"},
    )
    await server.start()
    stop = stop or asyncio.Event()
    loop = asyncio.get_running_loop()
    installed = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            loop.add_signal_handler(sig, stop.set)
            installed.append(sig)
    try:
        if on_ready:
            on_ready(server)
        await stop.wait()
    finally:
        for sig in installed:
            loop.remove_signal_handler(sig)
        await server.stop()
