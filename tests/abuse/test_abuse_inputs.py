"""Hostile and broken input (issue 14): bounded readers, time jumps, range-checked options.

Every case ends in the contract's way: exit 2 with one line naming the option, key, file or
line, or a valid result. Run in-process through ``uwbnav.cli.main.main`` (cheap), except where a
real process matters.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from uwbnav.cli.main import main
from uwbnav.errors import LogFormatError, MapError
from uwbnav.logs import reader
from uwbnav.logs.reader import iter_log, iter_objects
from uwbnav.records import Range, record_from_dict

REPO = Path(__file__).resolve().parents[2]
LAB = REPO / "maps" / "lab" / "lab.yaml"
SIM = REPO / "examples" / "sim.toml"


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _one_error_line(err: str, *needles: str) -> None:
    lines = [x for x in err.strip().splitlines() if "error" in x]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


# ---------------------------------------------------------------------------- log readers


def test_a_line_without_end_is_refused_after_the_limit_not_read_whole(tmp_path):
    p = tmp_path / "zero.jsonl"
    p.write_bytes(b"\0" * 5000)
    with pytest.raises(LogFormatError, match=r"zero\.jsonl:1: line longer than 4096 bytes"):
        list(iter_objects(p, max_line_bytes=4096))


def test_dev_zero_is_refused_with_file_and_line():
    with pytest.raises(LogFormatError, match=r"/dev/zero:1: line longer than"):
        list(iter_log("/dev/zero"))


def test_file_size_limit_names_file_and_line(tmp_path):
    p = tmp_path / "big.jsonl"
    p.write_text(
        "".join(json.dumps({"t": i * 0.1, "anchor": "A1", "range_m": 2.0}) + "\n" for i in range(100))
    )
    with pytest.raises(LogFormatError, match=r"big\.jsonl:\d+: log larger than 2000 bytes"):
        list(iter_objects(p, max_bytes=2000))


def test_the_default_limits_are_generous_for_real_logs():
    assert reader.MAX_LINE_BYTES >= 64 * 1024
    assert reader.MAX_LOG_BYTES >= 2000 * 10**6  # log.max_file_mb at its maximum


def test_a_cut_off_last_line_is_still_a_warning(tmp_path):
    p = tmp_path / "cut.jsonl"
    p.write_text('{"t": 0.1, "anchor": "A1", "range_m": 2.0}\n{"t": 0.2, "anch')
    warnings: list[str] = []
    recs = list(iter_log(p, warn=warnings.append))
    assert len(recs) == 1 and len(warnings) == 1 and "cut off" in warnings[0] and "cut.jsonl:2" in warnings[0]


@pytest.mark.parametrize(
    "line",
    [
        '{"t": 1' + "0" * 400 + ', "anchor": "A1", "range_m": 2}',  # t too large for a float
        '{"t": 1, "anchor": "A1", "range_m": 1' + "0" * 400 + "}",
        '{"t": 1, "type": "say", "priority": "loud"}',
        '{"t": 1, "type": "plan", "waypoints": [[1]]}',
        '{"t": 1, "type": "fix", "x": 1, "y": 2, "anchors": 5}',
        "[" * 100_000 + "]" * 100_000,
        '{"t": 1, "anchor": "A1", "range_m": 2, "x": ' + "1" * 5000 + "}",  # beyond int digits limit
    ],
)
def test_damaged_lines_in_the_middle_are_skipped_with_their_number(tmp_path, line):
    p = tmp_path / "bad.jsonl"
    good = json.dumps({"t": 0.0, "anchor": "A1", "range_m": 2.0})
    p.write_text(f"{good}\n{line}\n{good}\n")
    warnings: list[str] = []
    recs = list(iter_log(p, warn=warnings.append))
    assert len(recs) == 2
    assert len(warnings) == 1 and "bad.jsonl:2:" in warnings[0], warnings


def test_record_from_dict_raises_only_log_format_errors():
    for d in ({"t": 1, "type": "plan", "waypoints": 3}, {"t": 1, "type": "say", "priority": 99}):
        with pytest.raises(LogFormatError):
            record_from_dict(d)


# ---------------------------------------------------------------------------- time jumps


def _range_log(path: Path, extra: list[dict]) -> Path:
    lines = [{"t": i * 0.1, "anchor": a, "range_m": 3.0} for i in range(30) for a in ("A1", "A2", "A3", "A4")]
    path.write_text("".join(json.dumps(x) + "\n" for x in lines + extra))
    return path


@pytest.mark.parametrize("t_jump", [1e6, 1e9, 1e18])
def test_a_time_jump_in_a_log_is_one_warning_and_a_bounded_catch_up(tmp_path, capsys, caplog, t_jump):
    log = _range_log(tmp_path / "jump.jsonl", [{"t": t_jump, "type": "tick"}])
    with caplog.at_level(logging.WARNING):
        rc, out, err = _cli(capsys, "replay", str(log), "--config", str(SIM), "--json")
    assert rc == 0, err
    jumps = [r for r in caplog.records if "time jumps" in r.getMessage()]
    assert len(jumps) == 1, [r.getMessage() for r in caplog.records]
    events = [json.loads(x) for x in out.splitlines()]
    # 600 instants (60 s) at most get processed after the jump: a handful of events, not 1e7.
    assert len(events) < 400


def test_navigator_catch_up_is_capped_and_keeps_the_last_instant():
    from uwbnav.daemon import navigator as navmod
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import build_navigator

    nav = build_navigator(load_config(SIM))
    nav.tick(0.0)
    nav.tick(1e9)
    assert nav.counters["instants_skipped"] > 1e9
    before = nav.counters["instants_skipped"]
    nav.tick(1e9 + 0.25)  # after the jump, time runs on as usual
    assert nav.counters["instants_skipped"] == before
    assert navmod.MAX_CATCHUP_INSTANTS * nav.tick_s >= 30.0  # every timer still fires once


# ---------------------------------------------------------------------------- command-line numbers


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["simulate", "--seed", "-5"], ["--seed -5"]),
        (["simulate", "--trials", "1000000000000"], ["--trials 1000000000000"]),
        (["simulate", "--trials", "0"], ["--trials 0"]),
        (["simulate", "--plot-count", "-1"], ["--plot-count -1"]),
        (["simulate", "--workers", "100000"], ["--workers 100000"]),
        (["demo", "--seed", "-1"], ["--seed -1"]),
        (["plan", str(LAB), "--start", "1e9,1", "--goal", "window"], ["--start"]),
        (["plan", str(LAB), "--start", "nan,1", "--goal", "window"], ["--start"]),
        (
            ["plan", str(LAB), "--start", "1.05,0.6", "--goal", "window", "--png", "/nonexistent/dir/x.png"],
            ["--png", "/nonexistent/dir"],
        ),
        (
            ["plan", str(LAB), "--start", "1.05,0.6", "--goal", "window", "--body-radius", "-1"],
            ["--body-radius"],
        ),
        (["check", "--config", str(SIM), "--seconds", "-3"], ["--seconds -3"]),
        (["view", str(SIM), "--port", "70000"], ["--port 70000"]),
    ],
)
def test_out_of_range_options_exit_2_naming_the_option(capsys, argv, needles):
    rc, _out, err = _cli(capsys, *argv)
    assert rc == 2, err
    _one_error_line(err, *needles)


# ---------------------------------------------------------------------------- maps


def _ros_map(
    tmp_path: Path, resolution: float, size: tuple[int, int] = (10, 10), origin: str = "[0, 0, 0]"
) -> Path:
    w, h = size
    (tmp_path / "m.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + bytes([254]) * (w * h))
    p = tmp_path / "m.yaml"
    p.write_text(f"image: m.pgm\nresolution: {resolution}\norigin: {origin}\n")
    return p


@pytest.mark.parametrize("resolution", [1000000, 0.0001, 5.0])
def test_map_resolution_out_of_range_is_refused(tmp_path, resolution):
    from uwbnav.planning import load_map

    with pytest.raises(MapError, match=r"m\.yaml: field 'resolution'"):
        load_map(_ros_map(tmp_path, resolution))


def test_huge_map_images_are_refused_before_they_are_read(tmp_path):
    from uwbnav.planning import load_map

    (tmp_path / "m.pgm").write_bytes(b"P5\n100000 100000\n255\n" + b"\xfe" * 16)
    p = tmp_path / "m.yaml"
    p.write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapError, match=r"m\.pgm: PGM is 100000 x 100000 pixels"):
        load_map(p)


def test_map_origin_far_away_is_refused(tmp_path):
    from uwbnav.planning import load_map

    with pytest.raises(MapError, match="origin"):
        load_map(_ros_map(tmp_path, 0.1, origin="[1e12, 0, 0]"))


def test_map_million_resolution_plan_exits_2(tmp_path, capsys):
    rc, _out, err = _cli(capsys, "plan", str(_ros_map(tmp_path, 1000000)), "--start", "1,1", "--goal", "2,2")
    assert rc == 2
    _one_error_line(err, "m.yaml", "resolution")


def test_layout_with_absurd_size_is_refused_before_rendering(tmp_path):
    from uwbnav.planning import load_map

    p = tmp_path / "layout.yaml"
    p.write_text("name: big\nsize_m: [100000, 100000]\nresolution_m: 0.01\n")
    with pytest.raises(MapError, match=r"layout\.yaml"):
        load_map(p)


def test_map_yaml_too_large_is_refused(tmp_path):
    from uwbnav.planning import load_map

    p = tmp_path / "m.yaml"
    p.write_text("# " + "x" * (2 << 20) + "\nimage: m.pgm\n")
    with pytest.raises(MapError, match=r"m\.yaml: larger than"):
        load_map(p)


def test_replay_refuses_a_changed_map_and_warns_once_when_allowed(tmp_path, capsys):
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import session_header

    cfg = load_config(SIM)
    head = {"t": 0.0, "type": "session", "part": 0, **session_header(cfg)}
    assert len(head["map_sha256"]) == 64
    log = tmp_path / "s.jsonl"
    same = _range_log(tmp_path / "same.jsonl", [])
    log.write_text(json.dumps(head) + "\n" + same.read_text())
    rc, _out, err = _cli(capsys, "replay", str(log), "--config", str(SIM))
    assert rc == 0 and "map changed" not in err
    head["map_sha256"] = "0" * 64
    log.write_text(json.dumps(head) + "\n" + json.dumps(head | {"part": 1}) + "\n" + same.read_text())
    rc, _out, err = _cli(capsys, "replay", str(log), "--config", str(SIM))
    assert rc == 2 and "is not the one the session was recorded with" in err and "--allow-changed" in err
    assert len(err.strip().splitlines()) == 1
    rc, _out, err = _cli(capsys, "replay", str(log), "--config", str(SIM), "--allow-changed")
    assert rc == 0
    hits = [x for x in err.splitlines() if "map changed since this session was recorded" in x]
    assert len(hits) == 1 and "s.jsonl:1" in hits[0]


def test_range_record_from_a_plain_log_is_a_range():
    assert isinstance(record_from_dict({"t": 0, "anchor": "A1", "range_m": 1.0}), Range)
