"""The real Navigator under the daemon's map reload and calibration wiring (maps/lab).

* A map edited on disk reaches the planner as only the cells that changed, the route is replanned
  and the wearer hears that it changed; a malformed map is rejected and the old one kept.
* ``uwb.calibration`` reaches the Positioner both in ``run`` (``build_app``) and in ``replay``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import pytest

from uwbnav.cli.main import main
from uwbnav.daemon.config import config_from_dict, load_config
from uwbnav.daemon.mapwatch import MapWatcher
from uwbnav.daemon.wiring import build_app, build_navigator
from uwbnav.planning import load_map
from uwbnav.records import Heading, Range, Route, Say, Status

REPO = Path(__file__).resolve().parents[2]
LAB = REPO / "maps" / "lab"
TAG_Z = 1.7

pytestmark = pytest.mark.skipif(not (LAB / "lab.yaml").is_file(), reason="maps/lab not in this tree")


def _ranges(anchors, xy, t0, rounds, offsets=None):
    """Exact ranges from the tag at ``xy`` (plus per-anchor ``offsets``), round after round at 10 Hz."""
    offsets = offsets or {}
    out = []
    for k in range(rounds):
        for i, a in enumerate(anchors):
            d = math.dist((xy[0], xy[1], TAG_Z), (a["x"], a["y"], a["z"]))
            out.append(
                Range(round(t0 + k * 0.1 + i * 0.02, 3), a["id"], round(d + offsets.get(a["id"], 0.0), 4))
            )
    return out


def _feed(nav, recs):
    out = []
    for r in recs:
        out += nav.feed(r)
        if isinstance(r, Range) and r.anchor == "A4":  # a heading sample after each round
            out += nav.feed(Heading(r.t + 0.01, 45.0, (3, 3, 3, 3)))
    return out


def _block(pgm: Path, x0: float, x1: float, y0: float, y1: float, resolution_m: float = 0.1) -> None:
    """Paint a box of furniture into a P5 map image (its top row is the largest y)."""
    data = pgm.read_bytes()
    parts = data.split(b"\n")
    # header: magic, optional comments, "W H", maxval; then the raster
    header, i = [], 0
    while len([p for p in header if not p.startswith(b"#")]) < 3:
        header.append(parts[i])
        i += 1
    w, h = (int(v) for v in [p for p in header if not p.startswith(b"#")][1].split())
    offset = sum(len(p) + 1 for p in header)
    raster = bytearray(data[offset:])
    for row in range(int(y0 / resolution_m), int(y1 / resolution_m)):
        for col in range(int(x0 / resolution_m), int(x1 / resolution_m)):
            raster[(h - 1 - row) * w + col] = 0  # black = occupied
    pgm.write_bytes(data[:offset] + bytes(raster))
    st = pgm.stat()
    os.utime(pgm, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))  # coarse-mtime filesystems


@pytest.fixture
def lab(tmp_path):
    shutil.copytree(LAB, tmp_path / "lab")
    return tmp_path / "lab" / "lab.yaml"


def _anchors(navmap):
    return [a.to_dict() for a in navmap.anchors]


def test_a_map_edit_hands_only_the_changed_cells_to_the_planner_and_says_so(lab, monkeypatch):
    cfg = config_from_dict(
        {"map": {"path": str(lab)}, "uwb": {"method": "ls", "tag_height_m": TAG_Z}}, lab.parent / "c.toml"
    )
    navmap = load_map(lab)
    nav = build_navigator(cfg, navmap=navmap)
    anchors = _anchors(navmap)
    _feed(nav, _ranges(anchors, (1.5, 1.5), 0.0, 5))
    first = [r for r in nav.navigate_to(0.6, "window") if isinstance(r, Route)]
    assert first and first[0].waypoints and nav.state == "navigating"

    handed: list[int] = []
    dstar = type(nav.planner.planner)
    for name in ("update_cells", "update_costs"):  # whichever the planner uses for weighted maps
        real = getattr(dstar, name)

        def spy(self, changes, _real=real):
            handed.append(len(changes))
            return _real(self, changes)

        monkeypatch.setattr(dstar, name, spy)

    watcher = MapWatcher(lab, load_map, navmap=navmap, interval_s=0.1)
    _block(lab.parent / "lab.pgm", 2.7, 3.3, 0.8, 1.7)  # a cabinet moved across the route
    assert watcher.poll() is None  # seen once: the writer may still be busy
    change = watcher.poll()
    assert change is not None and change.accepted
    out = _feed(nav, _ranges(anchors, (1.5, 1.5), 0.7, 1))
    out += nav.reload_map(1.2, change.navmap)

    grid_cells = navmap.grid.size
    assert handed and 0 < sum(handed) < grid_cells // 10  # the changed cells, not the map
    routes = [r for r in out if isinstance(r, Route)]
    assert routes and routes[-1].reason == "map_change"
    assert routes[-1].waypoints != first[0].waypoints
    # silent: the next direction prompt says what to do; the change is a status for the page
    assert "route_changed" not in [s.command for s in out if isinstance(s, Say)]
    assert any(isinstance(s, Status) and s.source == "map" for s in out)
    assert nav.navmap is change.navmap


def test_a_malformed_map_is_rejected_with_its_reason_and_the_old_one_kept(lab, caplog):
    navmap = load_map(lab)
    watcher = MapWatcher(lab, load_map, navmap=navmap, interval_s=0.1)
    old_sha = watcher.sha256
    lab.write_text("image: lab.pgm\nresolution: -1\norigin: [0, 0, 0]\n")
    st = lab.stat()
    os.utime(lab, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))
    watcher.poll()
    change = watcher.poll()
    assert change is not None and not change.accepted
    assert "resolution" in change.reason and str(lab.name) in change.reason  # names the file and key
    assert watcher.sha256 == old_sha  # the old map is still the one in use
    assert "rejected, keeping the previous map" in caplog.text


def _calibrated_config(tmp_path, log, calibration=None):
    doc = [
        f'[map]\npath = "{LAB / "lab.yaml"}"',
        f'[uwb]\nbackend = "replay"\nreplay_path = "{log}"\nmethod = "ls"\ntag_height_m = {TAG_Z}',
        f'[imu]\nbackend = "replay"\nreplay_path = "{log}"',
        '[buttons]\nbackend = "none"',
        '[speech]\nbackend = "console"',
        f'[log]\ndir = "{tmp_path / "logs"}"',
        f'[daemon]\nstate_dir = "{tmp_path / "state"}"',
    ]
    if calibration is not None:
        doc[1] += f'\ncalibration = "{calibration}"'
    p = tmp_path / ("cal.toml" if calibration else "nocal.toml")
    p.write_text("\n".join(doc) + "\n")
    return p


def test_uwb_calibration_reaches_the_positioner_in_run_and_replay(tmp_path, capsys):
    offsets = {"A1": 0.31, "A2": 0.12, "A3": 0.45, "A4": 0.22}
    truth = (1.6, 2.2)
    anchors = _anchors(load_map(LAB / "lab.yaml"))
    log = tmp_path / "ranges.jsonl"
    log.write_text(
        "".join(
            json.dumps({k: v for k, v in r.to_dict().items() if k != "type"}) + "\n"
            for r in _ranges(anchors, truth, 0.0, 10, offsets)
        )
    )
    cal = tmp_path / "calib.json"
    cal.write_text(json.dumps({"offsets_m": offsets}))

    # run: the App the daemon would start carries the calibration in its Positioner
    app = build_app(load_config(_calibrated_config(tmp_path, log, cal)))
    try:
        assert app.nav.positioner.calibration.offsets_m == offsets
    finally:
        app.recorder.close()

    # replay: the same config gives fixes on the truth; without it they are off by the offsets
    def fixes(config):
        code = main(["replay", str(log), "--config", str(config), "--json"])
        out = capsys.readouterr()
        assert code == 0, out.err
        return [e for e in map(json.loads, out.out.splitlines()) if e["type"] == "fix"]

    def err(f):
        return math.hypot(f["x"] - truth[0], f["y"] - truth[1])

    calibrated = fixes(_calibrated_config(tmp_path, log, cal))
    assert calibrated and all(f["valid"] for f in calibrated)
    assert max(err(f) for f in calibrated) < 0.02
    raw = fixes(_calibrated_config(tmp_path, log))  # the offsets left in: wrong, or flagged unusable
    assert raw and all(err(f) > 0.05 or not f["valid"] for f in raw)
