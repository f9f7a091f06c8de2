"""``uwbnav bench web``: what the status page costs the real daemon's event loop, 0 vs 5 browsers.

The daemon itself runs in this process: :func:`uwbnav.daemon.wiring.build_app` on simulated
hardware in the bundled lab map (speed 1, the simulated person walking trip after trip), with the
status page enabled. Once the first trip has started, measurement windows alternate between no
browser and five (real SSE clients in a separate process, as phones on the Wi-Fi would be). In
each window a probe timer at 40 Hz inside the daemon's loop records how late it wakes: that is
the loop latency every daemon timer and sensor read feels, including the guidance tick. The time
``App.handle`` takes per sensor record (positioning, guidance, session log and the hub's
``publish``) is reported beside it, and so is the publish cost alone in a tight loop.

``abuse`` (issue 14): a real ``uwbnav run`` under 1,000 half-open connections and 50 stream
readers that never read (:func:`abuse_figures`): tick spacing p99 under abuse vs idle (target
within 5 %), whether a real client is still answered, descriptors / RSS / threads, and whether
the session log is complete.

The figure of merit is ``latency_ratio_5_vs_0`` (median window mean with 5 clients over the one
with none; target <= 1.10). Windows alternate because timer noise on a desktop or a Pi is of the
same order as the effect measured. The clients run on the same machine here, at nice 19 so that
their own CPU time is not charged to the daemon (on the helmet they are other machines); the
server side of every stream runs in the daemon's loop and is measured.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import math
import multiprocessing as mp
import os
import socket
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PROBE_HZ = 40.0
N_CLIENTS = 5
#: the simulated person needs a few seconds of button presses before the first trip starts
WARMUP_TIMEOUT_S = 60.0


async def _client_streams(url: str, n: int, stop: Any) -> None:
    import aiohttp

    async def one(session: aiohttp.ClientSession) -> None:
        async with session.get(url) as resp:
            async for _ in resp.content.iter_any():
                if stop.is_set():
                    return

    async with aiohttp.ClientSession() as session:
        tasks = [asyncio.create_task(one(session)) for _ in range(n)]
        while not stop.is_set():
            await asyncio.sleep(0.05)
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)


def _clients_main(url: str, n: int, stop: Any) -> None:
    """Child process: ``n`` browsers reading the stream until ``stop`` is set.

    It runs at the lowest CPU priority: on the helmet the browsers are other machines, so their
    own CPU time must not be charged to the daemon (the server side of every stream still is).
    """
    with contextlib.suppress(OSError, AttributeError):
        os.nice(19)
    asyncio.run(_client_streams(url, n, stop))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _config(workdir: Path) -> Any:
    from uwbnav.daemon.config import config_from_dict
    from uwbnav.sim.trial import bundled_map

    doc = {
        "daemon": {"state_dir": str(workdir / "state"), "ready_tone": False},
        "map": {"path": str(bundled_map("lab")), "watch": False},
        "uwb": {"backend": "sim"},
        "imu": {"backend": "sim"},
        "buttons": {"backend": "sim"},
        "speech": {"backend": "recording"},  # nothing on stdout but the figures
        "log": {"dir": str(workdir / "logs")},
        "sim": {"seed": 1, "speed": 1.0, "pause_s": 3.0},
        "status_page": {"enabled": True, "port": _free_port(), "rate_hz": 5.0},
    }
    return config_from_dict(doc, workdir / "bench.toml")


async def _wait(cond, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            raise RuntimeError(f"bench web: {what} within {timeout_s:g} s")
        await asyncio.sleep(0.05)


def _has_route(hub: Any) -> bool:
    return any(r.get("type") == "plan" for r in hub.snapshot()["records"])


class _Handled:
    """Wraps ``App.handle`` to time every sensor record the daemon processes."""

    def __init__(self, handle: Any) -> None:
        self.handle = handle
        self.seconds: list[float] = []

    def __call__(self, spec: Any, rec: Any) -> None:
        c0 = time.perf_counter()
        self.handle(spec, rec)
        self.seconds.append(time.perf_counter() - c0)


async def _window(app: Any, timed: _Handled, duration_s: float) -> dict[str, float]:
    """Probe the loop for ``duration_s``: wake-up lateness, handle time, CPU."""
    loop = asyncio.get_running_loop()
    period = 1.0 / PROBE_HZ
    lat: list[float] = []
    timed.seconds.clear()
    stats0 = app.hub.stats
    cpu0, wall0 = time.process_time(), time.perf_counter()
    start = loop.time() + period
    for k in range(int(duration_s * PROBE_HZ)):
        due = start + k * period
        await asyncio.sleep(max(0.0, due - loop.time()))
        lat.append(max(0.0, loop.time() - due))
    cpu = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    stats1 = app.hub.stats
    lat_us = np.asarray(lat) * 1e6
    handle_us = np.asarray(timed.seconds or [math.nan]) * 1e6
    return {
        "latency_mean_us": float(lat_us.mean()),
        "latency_p50_us": float(np.percentile(lat_us, 50)),
        "latency_p99_us": float(np.percentile(lat_us, 99)),
        "handle_us_per_record": float(handle_us.mean()),
        "records_per_s": len(timed.seconds) / duration_s,
        "cpu_fraction": cpu,
        "frames_sent": stats1["frames_sent"] - stats0["frames_sent"],
        "frames_dropped": stats1["frames_dropped"] - stats0["frames_dropped"],
    }


async def _with_clients(app: Any, timed: _Handled, duration_s: float) -> dict[str, float]:
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    url = f"{app.status_server.url}api/stream"
    proc = ctx.Process(target=_clients_main, args=(url, N_CLIENTS, stop), daemon=True)
    proc.start()
    try:
        await _wait(lambda: app.hub.stats["clients"] >= N_CLIENTS, 30.0, "the browsers did not connect")
        return await _window(app, timed, duration_s)
    finally:
        stop.set()
        await asyncio.get_running_loop().run_in_executor(None, proc.join, 10)
        if proc.is_alive():
            proc.terminate()
        await _wait(lambda: app.hub.stats["clients"] == 0, 15.0, "the browsers did not disconnect")


async def _daemon_rounds(rounds: int, duration_s: float) -> tuple[dict[int, list[dict[str, float]]], dict]:
    from uwbnav.daemon.wiring import build_app

    with tempfile.TemporaryDirectory(prefix="uwbnav-bench-web-") as tmp:
        app = build_app(_config(Path(tmp)))
        if app.status_server is None or app.hub is None:
            raise RuntimeError("bench web: the daemon was built without its status page")
        timed = _Handled(app.handle)
        app.handle = timed
        run = asyncio.create_task(app.run())
        runs: dict[int, list[dict[str, float]]] = {0: [], N_CLIENTS: []}
        try:
            await _wait(lambda: app.ready or run.done(), 30.0, "the daemon was not ready")
            await _wait(lambda: run.done() or _has_route(app.hub), WARMUP_TIMEOUT_S, "no trip started")
            for _ in range(rounds):
                runs[0].append(await _window(app, timed, duration_s))
                runs[N_CLIENTS].append(await _with_clients(app, timed, duration_s))
            if run.done():
                raise RuntimeError("bench web: the daemon stopped during the measurement")
            final = app.hub.stats
        finally:
            app.request_stop("bench done")
            await run
    return runs, final


def _publish_cost_us(n: int = 20_000) -> float:
    """``StatusHub.publish`` alone, a tight loop over a daemon-like record mix (µs per record)."""
    from uwbnav.web import StatusHub

    hub = StatusHub()
    recs = [
        {"t": 0.0, "type": "range", "anchor": "A1", "range_m": 3.2},
        {"t": 0.0, "type": "heading", "yaw_deg": 12.0, "calib": [3, 3, 3, 3]},
        {"t": 0.0, "type": "fix", "x": 1.0, "y": 2.0, "z": 1.7, "method": "filter", "valid": True},
    ]
    c0 = time.perf_counter()
    for k in range(n):
        hub.publish(recs[k % 3])
    return (time.perf_counter() - c0) / n * 1e6


def run(quick: bool = False) -> dict:
    """The daemon's loop latency with 0 vs 5 connected SSE clients, and the ratio 5 : 0."""
    duration_s = 2.0 if quick else 6.0
    rounds = 2 if quick else 5
    runs, final = asyncio.run(_daemon_rounds(rounds, duration_s))

    def med(n: int, key: str) -> float:
        return float(statistics.median(r[key] for r in runs[n]))

    out: dict[str, Any] = {
        "probe_hz": PROBE_HZ,
        "rate_hz": 5.0,
        "seconds_per_window": duration_s,
        "rounds": rounds,
        "publish_us_per_record": round(_publish_cost_us(), 3),
    }
    for n in (0, N_CLIENTS):
        out[f"clients_{n}"] = {
            k: med(n, k)
            for k in (
                "latency_mean_us",
                "latency_p50_us",
                "latency_p99_us",
                "handle_us_per_record",
                "records_per_s",
                "cpu_fraction",
            )
        }
        out[f"clients_{n}"]["frames_sent"] = int(sum(r["frames_sent"] for r in runs[n]))
        out[f"clients_{n}"]["frames_dropped"] = int(sum(r["frames_dropped"] for r in runs[n]))
    base = out["clients_0"]["latency_mean_us"]
    out[f"latency_ratio_{N_CLIENTS}_vs_0"] = (
        out[f"clients_{N_CLIENTS}"]["latency_mean_us"] / base if base > 0 else math.nan
    )
    p50 = out["clients_0"]["latency_p50_us"]
    out[f"latency_p50_ratio_{N_CLIENTS}_vs_0"] = (
        out[f"clients_{N_CLIENTS}"]["latency_p50_us"] / p50 if p50 > 0 else math.nan
    )
    out["target_ratio"] = 1.10
    out["publish_errors"] = final["publish_errors"] + final["records_rejected"]
    out["abuse"] = abuse_figures(quick)
    return out


# ---------------------------------------------------------------------------- abuse (issue 14)

#: The full-size abuse figure: 1,000 half-open connections and 50 stream readers that never read.
ABUSE_HALF_OPEN = 1000
ABUSE_IDLE_READERS = 50


def _proc_sample(pid: int) -> dict[str, int]:
    st: dict[str, str] = {}
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            k, _, v = line.partition(":")
            st[k] = v.strip()
    return {
        "fds": len(os.listdir(f"/proc/{pid}/fd")),
        "rss_kb": int(st["VmRSS"].split()[0]),
        "threads": int(st["Threads"]),
    }


def _tick_p(ticks: list[float], lo: float, hi: float, q: float) -> float:
    ts = [t for t in ticks if lo <= t <= hi]
    gaps = sorted(b - a for a, b in itertools.pairwise(ts))
    return 1000.0 * gaps[int(q * (len(gaps) - 1))] if gaps else math.nan


def abuse_figures(quick: bool = False) -> dict[str, Any]:
    """A real ``uwbnav run`` (examples/sim.toml, page on): tick spacing idle vs under a flood.

    An idle window, then ``ABUSE_HALF_OPEN`` half-open connections and ``ABUSE_IDLE_READERS``
    non-reading stream clients held for a window while a legitimate client asks ``/api/state``
    every 0.5 s. Tick spacing comes from the session log's own ``tick`` lines (the daemon's
    clock); descriptors, RSS and threads from ``/proc`` (Linux).
    """
    import json
    import signal
    import subprocess
    import sys
    import urllib.request

    half_open, readers = (200, 10) if quick else (ABUSE_HALF_OPEN, ABUSE_IDLE_READERS)
    idle_s, abuse_s = (4.0, 6.0) if quick else (15.0, 30.0)
    repo = Path(__file__).resolve().parents[3]
    with tempfile.TemporaryDirectory(prefix="uwbnav-bench-abuse-") as tmp:
        work = Path(tmp)
        port = _free_port()
        cfg = work / "sim.toml"
        text = (repo / "examples" / "sim.toml").read_text()
        text = text.replace("../maps/lab/lab.yaml", str(repo / "maps" / "lab" / "lab.yaml"))
        cfg.write_text(text + f"\n[status_page]\nenabled = true\nport = {port}\n")
        env = dict(os.environ, STATE_DIRECTORY=str(work / "state"), LOGS_DIRECTORY=str(work / "logs"))
        proc = subprocess.Popen(
            [sys.executable, "-m", "uwbnav", "run", "--config", str(cfg)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        held: list[socket.socket] = []
        try:
            t0 = time.monotonic()
            time.sleep(3.0 + idle_s)  # start-up, then the idle window
            idle = _proc_sample(proc.pid)
            t_abuse = time.monotonic() - t0

            def hold(data: bytes) -> None:
                s = socket.socket()
                s.settimeout(3)
                try:
                    s.connect(("127.0.0.1", port))
                    s.sendall(data)
                    held.append(s)
                except OSError:
                    s.close()

            for _ in range(readers):
                hold(b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            time.sleep(0.5)  # the streams are up (requests in progress) before the flood
            for _ in range(half_open):
                hold(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            peak = dict(idle)
            stats: dict[str, Any] = {}
            asked = answered = 0
            end = time.monotonic() + abuse_s
            while time.monotonic() < end:
                s = _proc_sample(proc.pid)
                peak = {k: max(peak[k], s[k]) for k in peak}
                asked += 1
                with (
                    contextlib.suppress(OSError, ValueError),
                    urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=5) as r,
                ):
                    stats = json.loads(r.read())["stats"]
                    answered += 1
                time.sleep(0.5)
            t_end = time.monotonic() - t0
        finally:
            for s in held:
                with contextlib.suppress(OSError):
                    s.close()
            proc.send_signal(signal.SIGTERM)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(10)
            if proc.poll() is None:
                proc.kill()
        logs = sorted((work / "logs").glob("session-*.jsonl"))
        lines = [json.loads(x) for x in logs[-1].read_text().splitlines()] if logs else []
    ticks = [x["t"] for x in lines if x.get("type") == "tick"]
    # The App clock starts ~at process start; the windows are on the same clock, give or take
    # the start-up, so each window is trimmed by 1 s at both ends.
    idle_p99 = _tick_p(ticks, 3.0, t_abuse - 1.0, 0.99)
    abuse_p99 = _tick_p(ticks, t_abuse + 1.0, t_end - 1.0, 0.99)
    return {
        "half_open": half_open,
        "idle_readers": readers,
        "tick_p99_idle_ms": round(idle_p99, 2),
        "tick_p99_abuse_ms": round(abuse_p99, 2),
        "tick_p99_ratio": round(abuse_p99 / idle_p99, 4) if idle_p99 > 0 else math.nan,
        "target_ratio": 1.05,
        "legit_answered": answered,
        "legit_asked": asked,
        "fds_idle": idle["fds"],
        "fds_peak": peak["fds"],
        "rss_mb_idle": round(idle["rss_kb"] / 1024, 1),
        "rss_mb_peak": round(peak["rss_kb"] / 1024, 1),
        "threads_peak": peak["threads"],
        "log_complete": bool(lines) and lines[-1].get("detail") == "SIGTERM",
        "conn_evicted": stats.get("conn_evicted", 0) if answered else 0,
        "stream_clients": stats.get("clients", 0) if answered else 0,
        "clients_dropped_slow": stats.get("clients_dropped_slow", 0) if answered else 0,
    }
