"""SessionRecorder: JSON Lines, header per part, rotation, disk cap, survives a kill."""

from __future__ import annotations

import datetime as dt
import json
import os

from uwbnav.logs.reader import read_log
from uwbnav.logs.recorder import SessionRecorder, session_stem
from uwbnav.records import Heading, Range, Say

START = dt.datetime(2025, 3, 4, 5, 6, 7, tzinfo=dt.UTC)


def _lines(p):
    return [json.loads(x) for x in p.read_text(encoding="utf-8").splitlines()]


def test_file_named_by_start_time_with_a_header_and_the_records(tmp_path):
    with SessionRecorder(tmp_path, started=START, header={"config": "x.toml"}) as rec:
        rec.write(Range(0.5, "A1", 3.2))
        rec.write(Heading(0.6, 90.0, (3, 3, 3, 3)))
        rec.write_line({"t": 0.7, "type": "tick"})
        rec.write(Say(0.7, "turn_left", "Rẽ trái."))
        path = rec.path
    assert path.name == "session-20250304T050607Z-000.jsonl"
    lines = _lines(path)
    assert lines[0]["type"] == "session" and lines[0]["config"] == "x.toml" and lines[0]["part"] == 0
    assert [d["type"] for d in lines[1:]] == ["range", "heading", "tick", "say"]
    assert "Rẽ trái." in path.read_text(encoding="utf-8")  # UTF-8 kept readable
    recs, report = read_log(path)
    assert [type(r).__name__ for r in recs] == ["Range", "Heading", "Say"]
    assert report.unknown_types == {"session": 1, "tick": 1}


def test_lines_reach_the_file_without_close(tmp_path):
    rec = SessionRecorder(tmp_path, started=START)
    rec.write(Range(1.0, "A1", 2.0))
    # line-buffered: another reader sees the line before any sync or close (crash safety)
    assert '"range"' in rec.path.read_text(encoding="utf-8")
    fd = rec.begin_sync()
    assert fd is not None
    SessionRecorder.finish_sync(fd)
    assert rec.begin_sync() is None  # nothing new since
    rec.close()
    rec.close()  # idempotent


def test_rotation_by_size_and_cap_on_total(tmp_path):
    old = tmp_path / "session-20200101T000000Z-000.jsonl"
    old.write_text("x" * 5000)
    rec = SessionRecorder(tmp_path, started=START, max_file_bytes=2000, max_total_bytes=6000)
    for i in range(200):
        rec.write(Range(i * 0.1, "A1", 1.0 + i * 0.001))
    rec.close()
    assert len(rec.paths) > 3
    assert not old.exists()  # the oldest session went first
    files = sorted(tmp_path.glob("session-*.jsonl"))
    assert sum(f.stat().st_size for f in files) <= 6000 + 2000  # cap, plus the part being written
    assert rec.path in files
    heads = [_lines(p)[0] for p in files]
    assert all(h["type"] == "session" for h in heads)
    assert [h["part"] for h in heads] == sorted(h["part"] for h in heads)


def test_two_starts_in_one_second_get_two_files(tmp_path):
    a = SessionRecorder(tmp_path, started=START)
    b = SessionRecorder(tmp_path, started=START)
    assert a.path != b.path
    assert b.path.name.startswith(session_stem(START) + "_2")
    a.close()
    b.close()


def test_a_write_error_is_survived(tmp_path, caplog):
    rec = SessionRecorder(tmp_path, started=START)
    os.close(rec._fh.fileno())  # the SD card went away
    for i in range(3):
        rec.write(Range(float(i), "A1", 1.0))
        rec.sync()
    assert rec.pending >= 1 and rec.dropped == 0  # kept for when the log can be written again
    assert "keeping up to" in caplog.text
    rec.close()


def test_an_unwritable_log_directory_means_no_log_not_no_daemon(tmp_path, caplog):
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("a file where the log directory should be")
    rec = SessionRecorder(blocker / "logs", started=START)
    assert rec.path is None and not rec.enabled
    assert "running WITHOUT a session log" in caplog.text and str(blocker / "logs") in caplog.text
    rec.write(Range(0.1, "A1", 2.0))  # every call still works
    rec.write_line({"t": 0.2, "type": "tick"})
    assert rec.begin_sync() is None
    rec.sync()
    rec.rotate()
    assert rec.pending == 2
    rec.close()
    assert rec.dropped == 2 and rec.pending == 0  # still not writable at close: counted as lost


def test_values_json_has_no_type_for_are_converted_not_fatal(tmp_path):
    import numpy as np

    with SessionRecorder(tmp_path, started=START) as rec:
        rec.write_line({"t": np.float32(0.5), "type": "status", "n": np.int64(3), "v": np.array([1.0, 2.0])})
        rec.write_line({"t": 0.6, "type": "status", "where": tmp_path})
        path = rec.path
    lines = _lines(path)
    assert lines[1] == {"t": 0.5, "type": "status", "n": 3, "v": [1.0, 2.0]}
    assert lines[2]["where"] == str(tmp_path)


def test_a_failed_rotation_keeps_the_daemon_running(tmp_path, monkeypatch, caplog):
    rec = SessionRecorder(tmp_path, started=START, max_file_bytes=500, max_total_bytes=10_000)

    def card_gone(self):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(SessionRecorder, "_open_part", card_gone)
    for i in range(30):  # crosses max_file_bytes: the rotation fails
        rec.write(Range(i * 0.1, "A1", 1.0))
    assert not rec.enabled and rec.pending > 0
    assert "keeping up to" in caplog.text
    rec.close()
    # what was written before the failure is intact and readable
    recs, report = read_log(rec.paths[0])
    assert len(recs) >= 3 and not report.skipped
