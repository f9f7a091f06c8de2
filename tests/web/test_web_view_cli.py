"""``uwbnav view``: argument handling and the served replay (the browser part is in test_web_browser)."""

from __future__ import annotations

import asyncio
import subprocess
import sys

import aiohttp
from web_support import walk_records, write_session

from uwbnav.anchors import parse_anchors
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
    assert r.returncode == 2 and "--host" in r.stderr and "--allow-remote" in r.stderr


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
    assert load_map_info(None) == ({}, "no map")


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
    nm = NavMap(g, 0.1, (0.0, 0.0), [Destination("window", 6.0, 6.0)], parse_anchors(ANCHORS, "test"))
    path = save_map(nm, tmp_path, "room")
    payload, desc = load_map_info(path)
    assert desc == str(path) and payload["name"] == "room"
    codes = rle_decode(payload["cells_rle"], payload["rows"] * payload["cols"])
    assert (codes == CELL_OBSTACLE).sum() == g.sum()
    assert (codes == CELL_INFLATED).sum() > 0  # the default body radius inflates the table
    assert payload["destinations"] == [{"name": "window", "x": 6.0, "y": 6.0}]
    assert [a["id"] for a in payload["anchors"]] == ["A1", "A2", "A3", "A4"]


def test_daemon_control_lines_replay_as_the_statuses_the_live_page_showed(tmp_path):
    s = tmp_path / "s.jsonl"
    recs = walk_records(duration_s=1.0)
    write_session(
        s,
        [
            {"t": 99.0, "type": "session", "part": 0},
            *recs,
            {"t": 101.0, "type": "tick"},
            {
                "t": 101.5,
                "type": "source",
                "source": "uwb",
                "state": "lost",
                "detail": "no records for 2.0 s",
            },
            {"t": 102.0, "type": "map", "state": "rejected", "path": "m.yaml", "reason": "m.pgm: bad size"},
            {
                "t": 103.0,
                "type": "source",
                "source": "uwb",
                "state": "ok",
                "detail": "records again",
                "was": "lost",
            },
        ],
    )
    got = load_session(s)
    assert got[: len(recs)] == recs  # ticks and the header are not records the page draws
    assert got[len(recs) :] == [
        {
            "t": 101.5,
            "type": "status",
            "source": "source:uwb",
            "state": "lost",
            "detail": "no records for 2.0 s",
        },
        {"t": 102.0, "type": "status", "source": "map", "state": "rejected", "detail": "m.pgm: bad size"},
        {"t": 103.0, "type": "status", "source": "source:uwb", "state": "ok", "detail": "records again"},
    ]


def _room_map(tmp_path):
    from web_support import ANCHORS, room_grid

    from uwbnav.planning.mapfile import save_map
    from uwbnav.planning.navmap import Destination, NavMap

    g, _ = room_grid()
    nm = NavMap(g, 0.1, (0.0, 0.0), [Destination("window", 6.0, 6.0)], parse_anchors(ANCHORS, "test"))
    return save_map(nm, tmp_path, "room")


def test_view_config_draws_the_daemon_map_with_its_body_radius_and_heading_offset(tmp_path):
    from uwbnav.daemon.config import load_config
    from uwbnav.web.payload import CELL_INFLATED, rle_decode

    map_path = _room_map(tmp_path)
    cfgs = {}
    for radius in (0.2, 0.45):
        cfg = tmp_path / f"r{radius}.toml"
        cfg.write_text(
            f'[map]\npath = "{map_path.as_posix()}"\n[imu]\nheading_offset_deg = -12.5\n'
            f"[planning]\nbody_radius_m = {radius}\n"
        )
        c = load_config(cfg)  # what `view --config` hands the page: plain values of the config
        payload, desc = load_map_info(
            c.map.path, heading_offset_deg=c.imu.heading_offset_deg, planning=c.params["planning"]
        )
        assert desc == str(map_path) and payload["name"] == "room"
        assert payload["heading_offset_deg"] == -12.5
        cfgs[radius] = (
            rle_decode(payload["cells_rle"], payload["rows"] * payload["cols"]) == CELL_INFLATED
        ).sum()
    assert 0 < cfgs[0.2] < cfgs[0.45]  # the zone the page shades is the config's, not a default


def test_view_config_errors_are_exit_2_naming_the_file(tmp_path):
    s = tmp_path / "s.jsonl"
    write_session(s, walk_records(duration_s=1.0))
    r = _view(str(s), "--config", str(tmp_path / "missing.toml"))
    assert r.returncode == 2 and "missing.toml" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text('[map]\npath = "nowhere.yaml"\n')
    r = _view(str(s), "--config", str(bad))
    assert r.returncode == 2 and "nowhere.yaml" in r.stderr and "Traceback" not in r.stderr
    r = _view(str(s), "--config", str(bad), "--map", str(tmp_path / "m.yaml"))
    assert r.returncode == 2 and "not allowed with" in r.stderr


# ---------------------------------------------------------------- the files the header recorded


def _recorded(tmp_path, **header_changes):
    from pathlib import Path

    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import session_header

    lab = Path(__file__).resolve().parents[2] / "maps" / "lab" / "lab.yaml"
    cfg = tmp_path / "helmet.toml"
    cfg.write_text(f'[map]\npath = "{lab}"\n[imu]\nheading_offset_deg = 7.5\n')
    head = {"t": 0.0, "type": "session", "part": 0, **session_header(load_config(cfg))}
    head.update(header_changes)
    head = {k: v for k, v in head.items() if v is not None}
    s = tmp_path / "s.jsonl"
    write_session(s, [head, *walk_records(duration_s=1.0)])
    return s, cfg, lab


def _drawn(session, **flags):
    import argparse

    from uwbnav.cli.view import drawn_files

    warnings: list[str] = []
    ns = argparse.Namespace(session=session, map=None, config=None, allow_changed=False)
    for k, v in flags.items():
        setattr(ns, k, v)
    return drawn_files(ns, warnings.append), warnings


def test_view_draws_what_the_session_header_recorded(tmp_path):
    s, cfg, lab = _recorded(tmp_path)
    assert _drawn(s) == ((None, cfg), [])  # the config: its map, heading offset and body radius
    from uwbnav.cli.view import page_map

    payload, desc = page_map(None, cfg)
    assert desc == str(lab) and payload["heading_offset_deg"] == 7.5
    s, _cfg, lab = _recorded(tmp_path, config=None)  # a header naming only the map
    assert _drawn(s) == ((lab, None), [])


def test_view_of_a_range_log_says_there_is_no_floor_plan(tmp_path):
    s = tmp_path / "r.jsonl"
    write_session(s, walk_records(duration_s=1.0))
    (files, warnings) = _drawn(s)
    assert files == (None, None) and "no session header" in warnings[0] and "--map" in warnings[0]


def test_view_map_flag_takes_a_bundled_name(tmp_path):
    s, _cfg, lab = _recorded(tmp_path)
    (files, warnings) = _drawn(s, map="lab")
    assert files == (lab, None) and warnings == []


def test_view_missing_or_changed_recorded_files_are_exit_2(tmp_path):
    import pytest

    from uwbnav.errors import MapError

    s, cfg, _lab = _recorded(tmp_path)
    cfg.unlink()
    r = _view(str(s), "--port", "0")
    assert r.returncode == 2 and str(cfg) in r.stderr and "is not there" in r.stderr
    assert "--config PATH or --map MAP" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    s, cfg, _lab = _recorded(tmp_path, map_sha256="0" * 64)
    r = _view(str(s), "--port", "0")
    assert r.returncode == 2 and "lab.yaml is not the one the session was recorded with" in r.stderr
    assert "--allow-changed" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    with pytest.raises(MapError):
        _drawn(s, map="lab")  # a flag's map is checked the same way
    (files, warnings) = _drawn(s, allow_changed=True)
    assert files == (None, cfg) and "used anyway (--allow-changed)" in warnings[0]
