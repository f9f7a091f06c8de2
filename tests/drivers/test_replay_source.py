import json
import logging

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


class FakeTime:
    """A clock and a sleep that advances it, so pacing is checked without wall-clock timing."""

    def __init__(self, overshoot_s=0.0):
        self.now = 100.0
        self.overshoot_s = overshoot_s
        self.sleeps = []

    def clock(self):
        return self.now

    async def sleep(self, s):
        self.sleeps.append(s)
        self.now += s + self.overshoot_s


async def test_speed_factor_keeps_recorded_gaps(tmp_path):
    ft = FakeTime()
    seen = []
    async for r in LogReplaySource(_log(tmp_path, LINES), speed=2.0, clock=ft.clock, sleep=ft.sleep):
        seen.append((r.t, ft.now))
    assert [round(now - 100.0, 6) for _, now in seen] == [0.0, 0.05, 0.1, 0.15]  # half the recorded gaps


async def test_recorded_speed_does_not_drift_when_sleeps_overshoot(tmp_path):
    lines = [{"t": 0.1 * k, "anchor": "A1", "range_m": 3.0} for k in range(50)]
    ft = FakeTime(overshoot_s=0.004)  # every sleep wakes 4 ms late
    recs = [
        r async for r in LogReplaySource(_log(tmp_path, lines), speed=1.0, clock=ft.clock, sleep=ft.sleep)
    ]
    assert len(recs) == 50
    assert ft.now - 100.0 == pytest.approx(4.9, abs=0.005)  # 49 gaps of 0.1 s, not 49 × 0.104 s


async def test_as_fast_as_possible_never_sleeps_for_real(tmp_path):
    ft = FakeTime()
    recs = [
        r async for r in LogReplaySource(_log(tmp_path, LINES), speed=None, clock=ft.clock, sleep=ft.sleep)
    ]
    assert len(recs) == 4 and all(s == 0 for s in ft.sleeps)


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
