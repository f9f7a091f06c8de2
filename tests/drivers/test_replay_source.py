import json
import logging
import time

import pytest

from uwbnav.drivers.replay import LogReplaySource
from uwbnav.errors import ConfigError
from uwbnav.records import ButtonEvent, Heading, Range


def _log(tmp_path, lines):
    p = tmp_path / "session.jsonl"
    p.write_text("".join(json.dumps(x) + "\n" if isinstance(x, dict) else x for x in lines))
    return p


LINES = [
    {"t": 0.0, "anchor": "A1", "range_m": 3.2},
    {"t": 0.1, "type": "heading", "yaw_deg": 90.0},
    "not json\n",
    {"t": 0.2, "type": "button", "button": "start"},
    {"t": 0.3, "type": "range", "anchor": "A2", "range_m": 4.0, "rssi_dbm": -80.0},
    '{"t": 0.4, "anchor": "A3", "ran',
]


async def test_replays_every_record_in_order_with_its_time(tmp_path, caplog):
    src = LogReplaySource(_log(tmp_path, LINES), speed=None)
    with caplog.at_level(logging.WARNING):
        recs = [r async for r in src]
    assert [type(r) for r in recs] == [Range, Heading, ButtonEvent, Range]
    assert [r.t for r in recs] == [0.0, 0.1, 0.2, 0.3]
    assert src.health.counters["skipped_lines"] == 2
    assert any(":3:" in m for m in caplog.messages) and any("cut off" in m for m in caplog.messages)


async def test_kinds_filter(tmp_path):
    recs = [r async for r in LogReplaySource(_log(tmp_path, LINES), speed=None, kinds={"range"})]
    assert [r.anchor for r in recs] == ["A1", "A2"]


async def test_speed_factor_keeps_recorded_gaps(tmp_path):
    t0 = time.monotonic()
    recs = [r async for r in LogReplaySource(_log(tmp_path, LINES), speed=2.0)]
    elapsed = time.monotonic() - t0
    assert len(recs) == 4
    assert elapsed >= 0.3 / 2.0 * 0.9  # recorded span 0.3 s at twice the speed


async def test_recorded_data_replays(data_dir):
    src = LogReplaySource(data_dir / "lias-moving-corners" / "ranges.jsonl", speed=None)
    n = 0
    async for r in src:
        assert isinstance(r, Range)
        n += 1
    assert n == 5992


def test_bad_speed_is_config_error(tmp_path):
    with pytest.raises(ConfigError):
        LogReplaySource(tmp_path / "x.jsonl", speed=0)
