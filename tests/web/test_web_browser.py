"""End to end in a real headless Chromium: the page loads, the walker's marker moves, a screenshot.

Daemon: ``uwbnav run`` on simulated hardware in the lab map with the status page enabled.
Live: a StatusServer fed in real time by a synthetic walk (the records the daemon publishes).
Replay: ``uwbnav view`` as a subprocess on a recorded session file.
"""

from __future__ import annotations

import asyncio
import contextlib
import subprocess
import sys

import pytest
from web_support import (
    CHROMIUM,
    LAUNCH_ARGS,
    browser_missing,
    daemon_stderr,
    free_port,
    running_daemon,
    walk_records,
    write_session,
)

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
        calib = await page.evaluate(
            "() => [...document.querySelectorAll('#imukv span span')]"
            ".map((e) => [e.textContent, getComputedStyle(e).color])"
        )
        # the daemon reloads a changed map: the open page fetches and draws the new one
        server.set_map({**payload, "name": "rearranged"})
        await page.wait_for_function("() => window.uwbnav.map().name === 'rearranged'", timeout=5_000)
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
    # health is coloured by value (the synthetic IMU reports mag calibration 2 of 3)
    ok, warn = "rgb(29, 127, 59)", "rgb(178, 107, 0)"
    assert calib[:4] == [["sys 3", ok], ["gyro 3", ok], ["accel 3", ok], ["mag 2", warn]]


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


async def test_running_simulated_daemon_serves_the_moving_walker(chromium, tmp_path):
    port = free_port()
    async with running_daemon(tmp_path, port) as proc:
        page = await chromium.new_page(viewport={"width": 1200, "height": 800})
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        for _ in range(100):  # the daemon needs a moment to load the map and bind
            try:
                await page.goto(f"http://127.0.0.1:{port}/")
                break
            except Exception:
                if proc.returncode is not None:
                    break
                await asyncio.sleep(0.2)
        assert proc.returncode is None, "uwbnav run exited early: " + daemon_stderr(tmp_path)
        await page.wait_for_function(HAS_MARKER, timeout=20_000)
        start = await page.evaluate("() => window.uwbnav.marker")
        await page.wait_for_function(MOVED, arg=start, timeout=40_000)
        # the simulated person chooses a goal with the buttons, then a route is drawn
        await page.wait_for_function("() => !!window.uwbnav.state.plan", timeout=40_000)
        await page.screenshot(path=str(tmp_path / "daemon.png"))
        info = await page.evaluate(
            "() => ({mode: window.uwbnav.mode, anchors: document.querySelectorAll('#anchors tr').length,"
            " say: document.getElementById('say').textContent,"
            " route: !!window.uwbnav.state.plan, track: window.uwbnav.state.track.length})"
        )
    assert info["mode"] == "live" and info["anchors"] == 4
    assert info["say"] != "waiting for the first instruction"
    assert info["route"] and info["track"] >= 2
    assert errors == []
    assert (tmp_path / "daemon.png").stat().st_size > 10_000
