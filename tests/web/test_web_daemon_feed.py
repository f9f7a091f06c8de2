"""What ``uwbnav run`` (simulated hardware, status page on) feeds the page: every kind of record.

The page's sensor health (range age per anchor, IMU calibration) and range circles need the raw
``range`` and ``heading`` records, not only what the Navigator emits.
"""

from __future__ import annotations

import asyncio

import aiohttp
import pytest
from web_support import daemon_stderr, free_port, running_daemon

pytestmark = pytest.mark.slow


async def _state_with_a_route(port: int, proc, directory, timeout_s: float = 30.0) -> dict:
    """Poll ``/api/state`` until the simulated person has started a trip."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    async with aiohttp.ClientSession() as s:
        while loop.time() < deadline and proc.returncode is None:
            try:
                async with s.get(f"http://127.0.0.1:{port}/api/state") as r:
                    st = await r.json()
                if any(rec.get("type") == "plan" for rec in st["records"]):
                    return st
            except aiohttp.ClientConnectionError:
                pass  # still loading the map
            await asyncio.sleep(0.3)
    raise AssertionError("no route on the status page: " + daemon_stderr(directory))


async def test_daemon_publishes_sensor_records_to_the_page(tmp_path):
    port = free_port()
    async with running_daemon(tmp_path, port) as proc:
        st = await _state_with_a_route(port, proc, tmp_path)
    kinds = [r["type"] for r in st["records"]]
    assert {"fix", "plan", "say"} <= set(kinds)
    anchors = {r["anchor"] for r in st["records"] if r["type"] == "range"}
    assert anchors == {"A1", "A2", "A3", "A4"}
    assert "heading" in kinds and "button" in kinds
