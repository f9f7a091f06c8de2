"""The live page and the replay page draw the same zones, from the same function and values."""

from __future__ import annotations

import numpy as np

from uwbnav.daemon.config import load_config
from uwbnav.daemon.wiring import build_app
from uwbnav.planning.inflation import inflate, walker_grid
from uwbnav.sim.trial import bundled_map
from uwbnav.web.payload import CELL_INFLATED, rle_decode
from uwbnav.web.replay import load_map_info


def _codes(payload: dict) -> np.ndarray:
    return rle_decode(payload["cells_rle"], payload["rows"] * payload["cols"])


def test_live_and_replay_pages_get_the_same_map_and_zone(tmp_path):
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(
        f'[map]\npath = "{bundled_map("lab").as_posix()}"\n'
        '[speech]\nbackend = "recording"\n'
        f'[log]\ndir = "{(tmp_path / "logs").as_posix()}"\n'
        "[imu]\nheading_offset_deg = 7.5\n"
        "[planning]\nbody_radius_m = 0.3\npassage_margin_m = 0.2\n"
        "[status_page]\nenabled = true\n"
    )
    cfg = load_config(cfg_path)
    app = build_app(cfg)  # what `uwbnav run` serves (nothing is started)
    live = app.status_server.map_info
    replay, _ = load_map_info(
        cfg.map.path, heading_offset_deg=cfg.imu.heading_offset_deg, planning=cfg.params["planning"]
    )
    assert live == replay
    # ... and the zone is the planner's lethal one (body radius + passage margin), not the body alone
    navmap = app.nav.navmap
    zone = walker_grid(navmap.grid, navmap.resolution_m, cfg.params["planning"]).inflated
    assert np.array_equal(app.nav.planner.inflated, zone)
    shaded = _codes(live) == CELL_INFLATED
    assert shaded.sum() == (zone & ~np.asarray(navmap.grid, bool)).sum()
    body_only = inflate(navmap.grid, navmap.resolution_m, 0.3) & ~np.asarray(navmap.grid, bool)
    assert shaded.sum() > body_only.sum()
