"""Regenerate docs/status-page.png from a real simulated daemon run, mid-trip.

    python docs/examples/status_page_screenshot.py [--out docs/status-page.png] [--via live|view]

It starts ``uwbnav run`` on simulated hardware in ``maps/lab`` with the status page enabled (the
simulated person picks destinations with the buttons and walks where the daemon tells them), opens
the page in headless Chromium (Debian's ``/usr/bin/chromium`` through Playwright) and waits until a
trip is well under way: a route, a track of a few metres, an instruction from the guide (not a
destination announcement) spoken in the last 3 s, and the walker still more than 1.5 m from the
goal. Then it saves the screenshot.

``--via live`` (the default) photographs the daemon's own page. ``--via view`` lets the daemon run
for ``--seconds``, stops it, and photographs ``uwbnav view`` playing its session log: the same
page, on replay. Exit status 0 when the picture was taken, 1 when the trip never got there.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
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
CONFIG = """
[daemon]
lang = "en"
state_dir = "{d}/state"
ready_tone = false
[map]
path = "{map}"
watch = false
[uwb]
backend = "sim"
method = "filter"
tag_height_m = 1.7
[imu]
backend = "sim"
[buttons]
backend = "sim"
[speech]
backend = "recording"
[log]
dir = "{d}/logs"
[sim]
seed = {seed}
speed = {speed}
pause_s = 3.0
[status_page]
enabled = true
port = {port}
"""
# Mid-trip: the guide is talking, the track is a few metres long, the goal is still ahead.
MID_TRIP = """() => {
  const u = window.uwbnav;
  if (!u || !u.ready || !u.marker) return false;
  const S = u.state, say = S.says[S.says.length - 1], f = S.fix;
  if (!S.plan || !f || !say || S.track.length < 60) return false;
  if (["ready", "destination", "navigating_to", "arrived", "stop"].includes(say.command)) return false;
  const now = u.mode === "replay" ? S.now : f.t;
  if (now - say.t > 3) return false;
  const goal = (u.map().destinations || []).find((d) => d.name === S.plan.goal);
  const w = S.plan.waypoints, end = goal ? [goal.x, goal.y] : w[w.length - 1];
  return Math.hypot(end[0] - f.x, end[1] - f.y) > 1.5;
}"""

SEEN = """() => { const u = window.uwbnav || {}, S = u.state || {};
  const say = (S.says || []).slice(-1)[0];
  return {ready: u.ready, mode: u.mode, track: (S.track || []).length, route: !!S.plan,
          last_said: say ? say.command : null, err: document.getElementById("msg").textContent}; }"""


def free_port() -> int:
    """A loopback TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _goto_when_up(page, url: str, proc, timeout_s: float = 30.0) -> None:
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while True:
        try:
            await page.goto(url)
            return
        except Exception:
            if proc.returncode is not None or loop.time() > deadline:
                raise RuntimeError(f"{url} did not come up") from None
            await asyncio.sleep(0.2)


async def _stop(proc) -> None:
    if proc.returncode is None:
        proc.terminate()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(proc.wait(), 10)
    if proc.returncode is None:
        proc.kill()
        await proc.wait()


async def _shoot(browser, url: str, proc, out: Path, timeout_s: float, viewport: tuple[int, int]) -> None:
    page = await browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    await _goto_when_up(page, url, proc)
    try:
        await page.wait_for_function(MID_TRIP, timeout=timeout_s * 1000, polling=200)
    except Exception as e:
        seen = await page.evaluate(SEEN)
        raise RuntimeError(
            f"no mid-trip moment within {timeout_s:g} s ({type(e).__name__}); the page shows {seen}"
        ) from None
    state = await page.evaluate(
        "() => ({say: document.getElementById('say').textContent, goal: window.uwbnav.state.plan.goal,"
        " track: window.uwbnav.state.track.length, mode: window.uwbnav.mode})"
    )
    await page.screenshot(path=str(out))
    print(f"{out}: {state['mode']}, going to {state['goal']}, {state['track']} track points, "
          f"last said {state['say']!r}")  # fmt: skip


async def main(args: argparse.Namespace) -> int:
    from playwright.async_api import async_playwright

    out = Path(args.out).resolve()
    with tempfile.TemporaryDirectory(prefix="uwbnav-shot-") as tmp:
        d = Path(tmp)
        port = free_port()
        cfg = d / "sim.toml"
        cfg.write_text(
            CONFIG.format(
                d=d.as_posix(), map=(REPO / "maps/lab/lab.yaml").as_posix(), port=port, seed=args.seed,
                speed=args.speed,
            )
        )  # fmt: skip
        daemon = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "uwbnav", "run", "--config", str(cfg),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        async with async_playwright() as pw:
            browser = await pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
            try:
                if args.via == "live":
                    await _shoot(
                        browser, f"http://127.0.0.1:{port}/", daemon, out, args.timeout, args.viewport
                    )
                    return 0
                await asyncio.sleep(args.seconds)
                await _stop(daemon)
                (log,) = sorted((d / "logs").glob("session-*.jsonl"))[:1]
                view_port = free_port()
                viewer = await asyncio.create_subprocess_exec(
                    sys.executable, "-m", "uwbnav", "view", str(log), "--map", str(REPO / "maps/lab/lab.yaml"),
                    "--port", str(view_port), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                )  # fmt: skip
                try:
                    url = f"http://127.0.0.1:{view_port}/?speed=2"
                    await _shoot(browser, url, viewer, out, args.timeout, args.viewport)
                finally:
                    await _stop(viewer)
                return 0
            finally:
                await browser.close()
                await _stop(daemon)


def _viewport(text: str) -> tuple[int, int]:
    w, _, h = text.partition("x")
    return int(w), int(h)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(REPO / "docs/status-page.png"), help="where to save the PNG")
    p.add_argument("--via", choices=("live", "view"), default="live", help="the daemon's page or its replay")
    p.add_argument("--seed", type=int, default=1, help="sim seed (another walk, another picture)")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per real second")
    p.add_argument("--seconds", type=float, default=40.0, help="--via view: how long the daemon runs")
    p.add_argument("--timeout", type=float, default=90.0, help="give up waiting for mid-trip after this")
    p.add_argument("--viewport", type=_viewport, default=(1280, 860), help="browser size, WxH")
    a = p.parse_args()
    try:
        sys.exit(asyncio.run(main(a)))
    except Exception as e:  # a script for people: one line, not a traceback
        print(f"status_page_screenshot: {e}", file=sys.stderr)
        sys.exit(1)
