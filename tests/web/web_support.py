"""Helpers for the status-page tests: a small room, a synthetic walk, how to start Chromium."""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np

from uwbnav.records import Fix, Heading, Priority, Range, Route, Say, Status
from uwbnav.web import map_payload

ANCHORS = [
    {"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4},
    {"id": "A2", "x": 7.5, "y": 0.0, "z": 2.4},
    {"id": "A3", "x": 7.5, "y": 7.5, "z": 2.4},
    {"id": "A4", "x": 0.0, "y": 7.5, "z": 2.4},
]
WAYPOINTS = ((1.0, 1.0), (1.0, 5.0), (6.0, 6.0))


def room_grid() -> tuple[np.ndarray, np.ndarray]:
    """75 x 75 cells: walls all round, a table in the middle; inflation one cell wider."""
    g = np.zeros((75, 75), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    g[30:40, 30:45] = True  # rows 30-39 = y 3.0-4.0 m
    inf = g.copy()
    inf[1:-1, 1:-1] |= g[:-2, 1:-1] | g[2:, 1:-1] | g[1:-1, :-2] | g[1:-1, 2:]
    return g, inf


def room_payload() -> dict:
    g, inf = room_grid()
    dest = [{"name": "window", "x": 6.0, "y": 6.0}, {"name": "door", "x": 0.8, "y": 6.8}]
    return map_payload(g, inf, 0.1, (0.0, 0.0), ANCHORS, dest, name="test room")


def walk_records(duration_s: float = 20.0, rate_hz: float = 10.0, t0: float = 100.0) -> list[dict]:
    """A walk along WAYPOINTS as session-log dicts: ranges, fixes, headings, a plan, instructions."""
    recs: list[dict] = [
        Status(t0, "uwb", "ok", "4 anchors").to_dict(),
        Route(t0, "window", WAYPOINTS, length_m=9.1, expanded=321).to_dict(),
        Say(t0, "go_straight", "Go straight", Priority.TURN).to_dict(),
    ]
    legs = [(WAYPOINTS[i], WAYPOINTS[i + 1]) for i in range(len(WAYPOINTS) - 1)]
    lengths = [math.dist(a, b) for a, b in legs]
    total = sum(lengths)
    n = int(duration_s * rate_hz)
    turned = False
    for k in range(1, n + 1):
        t = t0 + k / rate_hz
        s = total * k / n
        leg = 0
        while leg < len(legs) - 1 and s > lengths[leg]:
            s -= lengths[leg]
            leg += 1
        (ax, ay), (bx, by) = legs[leg]
        f = min(1.0, s / lengths[leg])
        x, y = ax + f * (bx - ax), ay + f * (by - ay)
        for a in ANCHORS:
            r = math.sqrt((a["x"] - x) ** 2 + (a["y"] - y) ** 2 + (a["z"] - 1.7) ** 2)
            recs.append(Range(t, a["id"], round(r, 3)).to_dict())
        bearing = math.degrees(math.atan2(bx - ax, by - ay)) % 360
        recs.append(Heading(t, bearing, (3, 3, 3, 2)).to_dict())
        recs.append(Fix(t, x, y, 1.7, "filter", ("A1", "A2", "A3", "A4"), 0.05, 0.12).to_dict())
        if leg == 1 and not turned:
            turned = True
            recs.append(Say(t, "turn_right", "Turn right", Priority.TURN).to_dict())
    recs.append(Say(t0 + duration_s, "arrived", "You have arrived at window", Priority.ARRIVAL).to_dict())
    return recs


CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None when they can."""
    if not (os.path.exists(CHROMIUM) and shutil.which(CHROMIUM)):
        return f"{CHROMIUM} is not installed (Debian package chromium)"
    try:
        import playwright.async_api  # noqa: F401
    except ImportError:
        return "the playwright python package is not installed"
    return None


def write_session(path, records: list[dict]) -> None:
    """Write records as a JSON Lines session log."""
    with open(path, "w", encoding="utf-8") as fh:
        for r in records:
            fh.write(json.dumps(r) + "\n")


def free_port() -> int:
    """A loopback TCP port nobody listens on right now (the daemon's config has no port 0)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SIM_CONFIG = """
[daemon]
state_dir = "{d}/state"
ready_tone = false
[map]
path = "{d}/lab.yaml"
watch = false
[uwb]
backend = "sim"
[imu]
backend = "sim"
[buttons]
backend = "sim"
[speech]
backend = "console"
[log]
dir = "{d}/logs"
[sim]
speed = 4.0
pause_s = 1.0
[status_page]
enabled = true
port = {port}
"""


def write_sim_config(directory: Path, port: int) -> Path:
    """A daemon config on simulated hardware in a copy of maps/lab, status page on ``port``."""
    from uwbnav.planning.layout import Layout

    repo = Path(__file__).resolve().parents[2]
    Layout.load(repo / "maps/lab/layout.yaml").save(directory, "lab")
    cfg = directory / "sim.toml"
    cfg.write_text(SIM_CONFIG.format(d=directory.as_posix(), port=port))
    return cfg


@contextlib.asynccontextmanager
async def running_daemon(directory: Path, port: int):
    """``uwbnav run`` on :func:`write_sim_config` as a subprocess; yields it, stops it after.

    Its stderr goes to ``directory/daemon.err`` (a pipe nobody reads could fill and block it).
    """
    cfg = write_sim_config(directory, port)
    err_path = directory / "daemon.err"
    with err_path.open("wb") as err:
        proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "uwbnav", "run", "--config", str(cfg),
            stdout=subprocess.DEVNULL, stderr=err,
        )  # fmt: skip
    try:
        yield proc
    finally:
        if proc.returncode is None:
            proc.terminate()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(proc.wait(), 10)
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


def daemon_stderr(directory: Path) -> str:
    """The tail of the daemon's stderr, for a failure message."""
    path = directory / "daemon.err"
    return path.read_text(errors="replace")[-2000:] if path.exists() else ""
