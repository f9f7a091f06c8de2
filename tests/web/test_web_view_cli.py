"""``uwbnav view``: argument handling and the served replay (the browser part is in test_web_browser)."""

from __future__ import annotations

import asyncio
import subprocess
import sys

import aiohttp
from web_support import walk_records, write_session

from uwbnav.web.replay import load_map_info, load_session, serve_session


def _view(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "uwbnav", "view", *args], capture_output=True, text=True, timeout=30
    )


def test_missing_or_empty_session_is_exit_2(tmp_path):
    r = _view(str(tmp_path / "nope.jsonl"))
    assert r.returncode == 2 and "no such log file" in r.stderr and "Traceback" not in r.stderr
    empty = tmp_path / "empty.jsonl"
    empty.write_text("not json\n{}\n")
    r = _view(str(empty))
    assert r.returncode == 2 and "no usable records" in r.stderr


def test_remote_host_without_token_is_exit_2(tmp_path):
    s = tmp_path / "s.jsonl"
    write_session(s, walk_records(duration_s=1.0))
    r = _view(str(s), "--host", "0.0.0.0", "--port", "0")
    assert r.returncode == 2 and "allow_remote" in r.stderr


def test_load_session_skips_damage_and_keeps_order(tmp_path):
    s = tmp_path / "s.jsonl"
    recs = walk_records(duration_s=1.0)
    write_session(s, recs)
    with s.open("a") as fh:
        fh.write('{"t": 5, "type": "ran')  # a crash cut the last line
    warnings: list[str] = []
    got = load_session(s, warn=warnings.append)
    assert len(got) == len(recs) and got[0] == recs[0]
    assert len(warnings) == 1 and "cut off" in warnings[0]


def test_no_map_gives_an_empty_payload():
    assert load_map_info(None, None) == ({}, "no map")


async def test_served_session_endpoint(tmp_path):
    recs = walk_records(duration_s=2.0)
    stop = asyncio.Event()
    servers = []
    task = asyncio.create_task(serve_session(recs, {}, port=0, on_ready=servers.append, stop=stop))
    while not servers:
        await asyncio.sleep(0.01)
    base = f"http://127.0.0.1:{servers[0].port}"
    try:
        async with aiohttp.ClientSession() as s:
            async with s.get(base + "/api/state") as r:
                assert (await r.json())["mode"] == "replay"
            async with s.get(base + "/api/session", headers={"Accept-Encoding": "gzip"}) as r:
                assert r.headers.get("Content-Encoding") == "gzip"
                body = await r.json()
    finally:
        stop.set()
        await task
    assert body["records"] == recs


def test_map_file_gives_grid_inflation_anchors_and_destinations(tmp_path):
    from web_support import ANCHORS, room_grid

    from uwbnav.planning.mapfile import save_map
    from uwbnav.planning.navmap import Destination, NavMap
    from uwbnav.web.payload import CELL_INFLATED, CELL_OBSTACLE, rle_decode

    g, _ = room_grid()
    nm = NavMap(g, 0.1, (0.0, 0.0), [Destination("window", 6.0, 6.0)], [dict(a) for a in ANCHORS])
    path = save_map(nm, tmp_path, "room")
    payload, desc = load_map_info(path)
    assert desc == str(path) and payload["name"] == "room"
    codes = rle_decode(payload["cells_rle"], payload["rows"] * payload["cols"])
    assert (codes == CELL_OBSTACLE).sum() == g.sum()
    assert (codes == CELL_INFLATED).sum() > 0  # the default body radius inflates the table
    assert payload["destinations"] == [{"name": "window", "x": 6.0, "y": 6.0}]
    assert [a["id"] for a in payload["anchors"]] == ["A1", "A2", "A3", "A4"]
