"""The black box never goes silent for good (issue 14): reopen after EMFILE / ENOSPC, bounded."""

from __future__ import annotations

import datetime as dt
import errno
import json
import os

from uwbnav.logs.reader import read_log
from uwbnav.logs.recorder import SessionRecorder
from uwbnav.records import Range

START = dt.datetime(2025, 1, 2, 3, 4, 5, tzinfo=dt.UTC)


def _lines(p):
    return [json.loads(x) for x in p.read_text().splitlines()]


def test_a_write_error_is_followed_by_a_new_part_with_everything_kept(tmp_path, caplog):
    rec = SessionRecorder(tmp_path, started=START)
    rec.write(Range(0.0, "A1", 1.0))
    os.close(rec._fh.fileno())  # the descriptor is gone under us (like EBADF/EIO from a yanked card)
    for i in range(1, 6):
        rec.write(Range(float(i), "A1", 1.0))
    assert not rec.enabled and rec.pending >= 5
    rec._retry_at = 0.0  # the backoff has passed
    rec.write(Range(6.0, "A1", 1.0))
    assert rec.enabled and rec.pending == 0 and rec.reopened == 1
    rec.close()
    assert len(rec.paths) == 2
    second = _lines(rec.paths[1])
    assert second[0]["type"] == "session" and second[0]["part"] == 1
    assert second[1]["type"] == "log" and second[1]["state"] == "resumed" and second[1]["dropped"] == 0
    ts = [x["t"] for x in second if x["type"] == "range"]
    assert ts[-1] == 6.0 and ts == sorted(ts) and {1.0, 2.0, 3.0, 4.0, 5.0} <= set(ts)
    assert "session log resumed" in caplog.text
    # every part reads back cleanly, one after another
    for p in rec.paths:
        read_log(p)


def test_enospc_until_it_clears_then_resumes_and_says_what_was_dropped(tmp_path, monkeypatch, caplog):
    rec = SessionRecorder(tmp_path, started=START)
    rec.max_pending_lines = 3
    real_open_part = SessionRecorder._open_part
    full = {"on": True}

    def open_part(self):
        if full["on"]:
            raise OSError(errno.ENOSPC, "No space left on device")
        real_open_part(self)

    monkeypatch.setattr(SessionRecorder, "_open_part", open_part)
    rec._fail(OSError(errno.ENOSPC, "No space left on device"))
    for i in range(10):
        rec._retry_at = 0.0
        rec.write(Range(float(i), "A1", 1.0))  # each write retries, each reopen fails
    assert rec.pending == 3 and rec.dropped == 7
    full["on"] = False  # space freed
    rec._retry_at = 0.0
    rec.write(Range(10.0, "A1", 1.0))
    assert rec.enabled
    rec.close()
    lines = _lines(rec.paths[-1])
    note = next(x for x in lines if x["type"] == "log")
    assert note["error"] == "ENOSPC" and note["kept"] == 3 and note["dropped"] == 7
    assert note["dropped_from_t"] == 3.0 and note["dropped_to_t"] == 9.0
    assert [x["t"] for x in lines if x["type"] == "range"] == [0.0, 1.0, 2.0, 10.0]
    assert caplog.text.count("write failed") == 1  # logged once, not per line


def test_memory_stays_bounded_while_the_card_is_gone(tmp_path, monkeypatch):
    rec = SessionRecorder(tmp_path, started=START)

    def gone(self):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(SessionRecorder, "_open_part", gone)
    rec._fail(OSError(errno.EIO, "Input/output error"))
    for i in range(rec.max_pending_lines + 500):
        rec.write_line({"t": i * 0.01, "type": "tick"})
    assert rec.pending == rec.max_pending_lines and rec.dropped == 500
    rec.close()
