"""End to end in a real headless Chromium: the page loads, the walker's marker moves, a screenshot.

Daemon: ``uwbnav run`` on simulated hardware in the lab map with the status page enabled.
Live: a StatusServer fed in real time by a synthetic walk (the records the daemon publishes).
Replay: ``uwbnav view`` as a subprocess on a recorded session file.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from web_support import CHROMIUM, LAUNCH_ARGS, browser_missing, walk_records, write_session

from uwbnav.web import StatusHub, StatusServer

pytestmark = [pytest.mark.browser, pytest.mark.slow]

MOVED = """(start) => {
  const m = window.uwbnav && window.uwbnav.marker;
  return !!m && Math.hypot(m.x - start.x, m.y - start.y) > 20;
}"""
HAS_MARKER = "() => !!(window.uwbnav && window.uwbnav.ready && window.uwbnav.marker)"


@pytest.fixture
async def chromium():
    reason = browser_missing()
    if reason:
        pytest.skip(reason)
    from playwright.async_api import async_playwright

    async with async_playwright() as pw:
        browser = await pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
        try:
            yield browser
        finally:
            await browser.close()


async def _feed(hub: StatusHub, records: list[dict], speed: float) -> None:
    """Publish records on their own clock (divided by ``speed``), as the daemon would."""
    t0 = records[0]["t"]
    loop = asyncio.get_running_loop()
    start = loop.time()
    for r in records:
        delay = (r["t"] - t0) / speed - (loop.time() - start)
        if delay > 0:
            await asyncio.sleep(delay)
        hub.publish(r)


async def _watch_marker_move(page, shot) -> dict:
    await page.wait_for_function(HAS_MARKER, timeout=15_000)
    start = await page.evaluate("() => window.uwbnav.marker")
    await page.wait_for_function(MOVED, arg=start, timeout=15_000)
    await page.screenshot(path=str(shot))
    return await page.evaluate(
        "() => ({say: document.getElementById('say').textContent, mode: window.uwbnav.mode,"
        " frames: window.uwbnav.frames, fixes: window.uwbnav.fixes, err: document.getElementById('msg').textContent})"
    )


async def test_live_page_shows_the_walker_moving(chromium, payload, tmp_path):
    hub = StatusHub(rate_hz=5.0)
    token = "e2e-token-0123456789"
    server = StatusServer(hub, payload, port=0, token=token)
    await server.start()
    records = walk_records(duration_s=20.0)
    feeder = asyncio.create_task(_feed(hub, records, speed=4.0))
    errors: list[str] = []
    try:
        page = await chromium.new_page(viewport={"width": 1200, "height": 800})
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        await page.goto(server.url)
        info = await _watch_marker_move(page, tmp_path / "live.png")
    finally:
        feeder.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await feeder
        await server.stop()
    assert (tmp_path / "live.png").stat().st_size > 10_000
    assert info["mode"] == "live" and info["err"] == ""
    assert info["frames"] >= 2 and info["fixes"] >= 2
    assert info["say"] in {"Go straight", "Turn right", "You have arrived at window"}
    assert errors == []
    assert hub.stats["frames_sent"] >= 2


async def test_page_without_token_reports_it(chromium, payload):
    hub = StatusHub()
    server = StatusServer(hub, payload, port=0, token="e2e-token-0123456789")
    await server.start()
    try:
        page = await chromium.new_page()
        resp = await page.goto(server.url.split("?")[0])
        assert resp is not None and resp.status == 401
    finally:
        await server.stop()


async def test_replay_of_a_session_file_in_uwbnav_view(chromium, tmp_path):
    session = tmp_path / "session.jsonl"
    write_session(session, walk_records(duration_s=20.0))
    proc = await asyncio.create_subprocess_exec(
        sys.executable,
        "-m",
        "uwbnav",
        "view",
        str(session),
        "--port",
        "0",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        assert proc.stdout is not None
        line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()
        assert "http://127.0.0.1:" in line, line
        url = line[line.index("http://") :].split()[0]
        page = await chromium.new_page(viewport={"width": 390, "height": 844})  # a phone
        await page.goto(url + "?speed=4")
        info = await _watch_marker_move(page, tmp_path / "replay.png")
        assert info["mode"] == "replay" and info["err"] == ""
        # seek back to the start: the state is rebuilt from the records, the marker returns
        await page.evaluate("() => { document.getElementById('pplay').click(); }")
        await page.evaluate(
            "() => { const s = document.getElementById('pseek'); s.value = s.min;"
            " s.dispatchEvent(new Event('input')); }"
        )
        fixes = await page.evaluate("() => window.uwbnav.state.fixes")
        assert fixes <= 1
    finally:
        proc.terminate()
        await asyncio.wait_for(proc.wait(), 10)
    assert (tmp_path / "replay.png").stat().st_size > 5_000


def _free_port() -> int:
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


async def test_running_simulated_daemon_serves_the_moving_walker(chromium, tmp_path):
    from uwbnav.planning.layout import Layout

    repo = Path(__file__).resolve().parents[2]
    Layout.load(repo / "maps/lab/layout.yaml").save(tmp_path, "lab")
    port = _free_port()
    cfg = tmp_path / "sim.toml"
    cfg.write_text(SIM_CONFIG.format(d=tmp_path.as_posix(), port=port))
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "uwbnav", "run", "--config", str(cfg),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        page = await chromium.new_page(viewport={"width": 1200, "height": 800})
        for _ in range(100):  # the daemon needs a moment to load the map and bind
            try:
                await page.goto(f"http://127.0.0.1:{port}/")
                break
            except Exception:
                if proc.returncode is not None:
                    break
                await asyncio.sleep(0.2)
        assert proc.returncode is None, "uwbnav run exited early"
        await page.wait_for_function(HAS_MARKER, timeout=20_000)
        start = await page.evaluate("() => window.uwbnav.marker")
        await page.wait_for_function(MOVED, arg=start, timeout=40_000)
        await page.screenshot(path=str(tmp_path / "daemon.png"))
        info = await page.evaluate(
            "() => ({mode: window.uwbnav.mode, anchors: document.querySelectorAll('#anchors tr').length,"
            " say: document.getElementById('say').textContent})"
        )
    finally:
        proc.terminate()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(proc.wait(), 10)
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
    assert info["mode"] == "live" and info["anchors"] == 4
    assert info["say"] != "waiting for the first instruction"
    assert (tmp_path / "daemon.png").stat().st_size > 10_000
