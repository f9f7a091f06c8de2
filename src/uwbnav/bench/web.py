"""``uwbnav bench web``: what the status page costs the daemon's event loop.

A loop shaped like the daemon's feeds records at the simulator's rates (4 anchors x 10 Hz ranges,
20 Hz heading, 10 Hz fixes, an instruction every 2 s) into a :class:`StatusHub` served by a real
:class:`StatusServer`, while 0 or 5 browsers (real SSE clients in a separate process, as phones
would be) are connected. Per tick it measures the loop latency: how late the tick woke up plus the
time its publishes took. The figure of merit is ``latency_ratio_5_vs_0`` (target <= 1.10).
Conditions alternate over several rounds and the median is kept, because timer noise on a
desktop or a Pi is of the same order as the effect measured.
"""

from __future__ import annotations

import asyncio
import math
import multiprocessing as mp
import statistics
import time
from typing import Any

import numpy as np

from uwbnav.web import StatusHub, StatusServer, map_payload

TICK_HZ = 40.0  # one range per tick: 4 anchors x 10 Hz
ANCHORS = [
    {"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4},
    {"id": "A2", "x": 7.5, "y": 0.0, "z": 2.4},
    {"id": "A3", "x": 7.5, "y": 7.5, "z": 2.4},
    {"id": "A4", "x": 0.0, "y": 7.5, "z": 2.4},
]


def _room() -> dict:
    g = np.zeros((75, 75), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    g[30:40, 30:45] = True
    return map_payload(g, g, 0.1, (0.0, 0.0), ANCHORS, [{"name": "window", "x": 6.0, "y": 6.0}], "bench")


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
    """Child process: ``n`` browsers reading the stream until ``stop`` is set."""
    asyncio.run(_client_streams(url, n, stop))


def _tick_records(k: int, t: float) -> list[dict]:
    a = ANCHORS[k % 4]
    x, y = 3.75 + 2.5 * math.cos(t / 5), 3.75 + 2.5 * math.sin(t / 5)
    out = [{"t": t, "type": "range", "anchor": a["id"], "range_m": math.hypot(a["x"] - x, a["y"] - y)}]
    if k % 2 == 0:
        out.append({"t": t, "type": "heading", "yaw_deg": (t * 10) % 360, "calib": [3, 3, 3, 3]})
    if k % 4 == 0:
        out.append(
            {"t": t, "type": "fix", "x": x, "y": y, "z": 1.7, "method": "filter", "anchors": ["A1", "A2", "A3", "A4"],
             "residual_m": 0.05, "error_m": 0.1, "valid": True, "planar": False, "note": ""}
        )  # fmt: skip
    if k % 80 == 0:
        out.append({"t": t, "type": "say", "command": "go_straight", "text": "Go straight", "priority": 2})
    return out


async def _measure(n_clients: int, duration_s: float) -> dict[str, float]:
    hub = StatusHub(rate_hz=5.0)
    server = StatusServer(hub, _room(), port=0)
    await server.start()
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    proc = None
    try:
        if n_clients:
            proc = ctx.Process(
                target=_clients_main, args=(f"{server.url}api/stream", n_clients, stop), daemon=True
            )
            proc.start()
            deadline = time.monotonic() + 30
            while hub.stats["clients"] < n_clients:
                if time.monotonic() > deadline:
                    raise RuntimeError("bench web: the client process did not connect")
                await asyncio.sleep(0.05)
        loop = asyncio.get_running_loop()
        period = 1.0 / TICK_HZ
        lat: list[float] = []
        cost: list[float] = []
        n_ticks = int(duration_s * TICK_HZ)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        start = loop.time() + period
        for k in range(n_ticks):
            due = start + k * period
            await asyncio.sleep(max(0.0, due - loop.time()))
            woke = loop.time()
            recs = _tick_records(k, woke)
            c0 = time.perf_counter()
            for r in recs:
                hub.publish(r)
            c1 = time.perf_counter()
            cost.append((c1 - c0) / len(recs))
            lat.append(max(0.0, woke - due) + (c1 - c0))
        cpu = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
        stats = hub.stats
    finally:
        stop.set()
        if proc is not None:
            proc.join(10)
            if proc.is_alive():
                proc.terminate()
        await server.stop()
    lat_us = np.asarray(lat) * 1e6
    return {
        "latency_mean_us": float(lat_us.mean()),
        "latency_p99_us": float(np.percentile(lat_us, 99)),
        "publish_us_per_record": float(np.mean(cost) * 1e6),
        "cpu_fraction": cpu,
        "frames_sent": stats["frames_sent"],
        "frames_dropped": stats["frames_dropped"],
    }


def run(quick: bool = False) -> dict:
    """0 vs 5 connected SSE clients: loop latency, publish cost, CPU, and the ratio 5 : 0."""
    duration_s = 2.0 if quick else 8.0
    rounds = 2 if quick else 4
    runs: dict[int, list[dict[str, float]]] = {0: [], 5: []}
    for _ in range(rounds):
        for n in (0, 5):
            runs[n].append(asyncio.run(_measure(n, duration_s)))

    def med(n: int, key: str) -> float:
        return float(statistics.median(r[key] for r in runs[n]))

    out: dict[str, Any] = {
        "tick_hz": TICK_HZ,
        "rate_hz": 5.0,
        "seconds_per_run": duration_s,
        "rounds": rounds,
    }
    for n in (0, 5):
        out[f"clients_{n}"] = {
            k: med(n, k)
            for k in ("latency_mean_us", "latency_p99_us", "publish_us_per_record", "cpu_fraction")
        }
        out[f"clients_{n}"]["frames_sent"] = int(sum(r["frames_sent"] for r in runs[n]))
        out[f"clients_{n}"]["frames_dropped"] = int(sum(r["frames_dropped"] for r in runs[n]))
    base = out["clients_0"]["latency_mean_us"]
    out["latency_ratio_5_vs_0"] = out["clients_5"]["latency_mean_us"] / base if base > 0 else math.nan
    out["target_ratio"] = 1.10
    return out
