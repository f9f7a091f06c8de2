from __future__ import annotations

import json

import pytest

from uwbnav.errors import LogFormatError
from uwbnav.frames import bearing_deg, deviation_deg, wrap180
from uwbnav.logs import read_log
from uwbnav.records import ButtonEvent, Fix, Heading, Priority, Range, Route, Say, Status, record_from_dict


@pytest.mark.parametrize(
    "rec",
    [
        Range(1.0, "A1", 3.2, rssi_dbm=-80.0, fp_power_dbm=-82.0),
        Heading(2.0, 359.9, (3, 3, 3, 2)),
        ButtonEvent(3.0, "start", "hold"),
        Fix(4.0, 1.0, 2.0, 0.9, "filter", ("A1", "A2"), 0.05, 0.08, True, True, ""),
        Route(5.0, "door", ((0.0, 0.0), (1.0, 1.0)), 1.41, 12, "initial"),
        Say(6.0, "turn_left", "Turn left", Priority.TURN),
        Status(7.0, "uwb", "lost", "no ranges for 2 s"),
    ],
)
def test_round_trip(rec):
    assert record_from_dict(json.loads(json.dumps(rec.to_dict()))) == rec


def test_line_without_type_is_a_range():
    assert record_from_dict({"t": 0.5, "anchor": "A1", "range_m": 2.0}) == Range(0.5, "A1", 2.0)


def test_unknown_type_is_ignored_not_an_error():
    assert record_from_dict({"t": 0.5, "type": "future_thing"}) is None


@pytest.mark.parametrize(
    "bad",
    [
        {"anchor": "A1", "range_m": 1.0},
        {"t": 1, "anchor": "A1", "range_m": "x"},
        {"t": 1, "type": "button", "button": "x"},
    ],
)
def test_malformed_known_type_names_the_key(bad):
    with pytest.raises(LogFormatError):
        record_from_dict(bad)


def test_reader_skips_cut_off_tail_with_warning(tmp_path):
    p = tmp_path / "s.jsonl"
    p.write_text(
        '{"t": 0.0, "anchor": "A1", "range_m": 1.0}\nnot json\n{"t": 1.0, "anchor": "A2", "range_m": 2.0}\n{"t": 2.0, "anc'
    )
    warnings: list[str] = []
    recs, rep = read_log(p, warn=warnings.append)
    assert [r.anchor for r in recs] == ["A1", "A2"]
    assert rep.truncated_tail
    assert len(warnings) == 2 and ":2:" in warnings[0] and ":4:" in warnings[1]


def test_reader_strict_raises_on_middle_garbage(tmp_path):
    p = tmp_path / "s.jsonl"
    p.write_text(
        '{"t": 0.0, "anchor": "A1", "range_m": 1.0}\ngarbage\n{"t": 1.0, "anchor": "A2", "range_m": 2.0}\n'
    )
    with pytest.raises(LogFormatError, match=":2:"):
        read_log(p, strict=True)


def test_frames():
    assert bearing_deg(0, 1) == 0.0
    assert bearing_deg(1, 0) == 90.0
    assert bearing_deg(0, -1) == 180.0
    assert bearing_deg(-1, 0) == 270.0
    assert wrap180(180.0) == 180.0 and wrap180(-180.0) == 180.0 and wrap180(190.0) == -170.0
    assert deviation_deg(10.0, 350.0) == 20.0
    assert deviation_deg(350.0, 10.0) == -20.0


def test_heading_linear_acceleration_round_trips_and_is_optional():
    h = Heading(2.0, 10.5, (3, 3, 3, 3), lin_acc_mps2=(0.12, -0.5, 1.93))
    d = h.to_dict()
    assert d["lin_acc_mps2"] == [0.12, -0.5, 1.93]
    assert record_from_dict(json.loads(json.dumps(d))) == h
    # an older log's heading line (no key) reads as before: no acceleration, nothing else changed
    old = {"t": 2.0, "type": "heading", "yaw_deg": 10.5, "calib": [3, 3, 3, 3]}
    assert record_from_dict(old) == Heading(2.0, 10.5, (3, 3, 3, 3))
    assert "lin_acc_mps2" not in Heading(2.0, 10.5).to_dict()
    assert record_from_dict({**old, "lin_acc_mps2": None}) == Heading(2.0, 10.5, (3, 3, 3, 3))


@pytest.mark.parametrize(
    "bad",
    [[1.0, 2.0], [1.0, "x", 0.0], [True, 0.0, 0.0], "0,0,0", {"x": 1}, [0.0, 0.0, 1e6], [0.0, 0.0, 10**400]],
)
def test_malformed_linear_acceleration_skips_the_line_with_a_note(tmp_path, bad):
    p = tmp_path / "s.jsonl"
    lines = [
        {"t": 0.0, "type": "heading", "yaw_deg": 1.0, "lin_acc_mps2": [0.0, 0.0, 0.1]},
        {"t": 0.05, "type": "heading", "yaw_deg": 2.0, "lin_acc_mps2": bad},
        {"t": 0.1, "type": "heading", "yaw_deg": 3.0},
    ]
    p.write_text("".join(json.dumps(x) + "\n" for x in lines))
    warnings: list[str] = []
    recs, rep = read_log(p, warn=warnings.append)
    assert [r.yaw_deg for r in recs] == [1.0, 3.0]
    assert recs[0].lin_acc_mps2 == (0.0, 0.0, 0.1) and recs[1].lin_acc_mps2 is None
    assert len(warnings) == 1 and ":2:" in warnings[0] and "lin_acc_mps2" in warnings[0]
    assert "line skipped" in warnings[0] and rep.skipped == warnings
