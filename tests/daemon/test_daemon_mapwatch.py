"""MapWatcher: settled, real changes load; a bad map is rejected and the old one kept."""

from __future__ import annotations

import os

from uwbnav.daemon.mapwatch import MapWatcher


def _loader(path):
    text = path.read_text()
    if "bad" in text:
        raise ValueError(f"{path}: line 1: bad map")
    return {"text": text}


def _bump(p, text):
    p.write_text(text)
    st = p.stat()
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))  # coarse-mtime filesystems


def test_change_is_loaded_after_it_settles(tmp_path):
    m = tmp_path / "room.yaml"
    m.write_text("v1")
    w = MapWatcher(m, _loader, interval_s=0.1)
    assert w.poll() is None
    _bump(m, "v2")
    assert w.poll() is None  # first sight of the change: the writer may not be done
    ch = w.poll()
    assert ch is not None and ch.accepted and ch.navmap == {"text": "v2"}
    assert w.poll() is None


def test_touch_without_content_change_does_nothing(tmp_path):
    m = tmp_path / "room.yaml"
    m.write_text("v1")
    w = MapWatcher(m, _loader)
    _bump(m, "v1")
    assert w.poll() is None
    assert w.poll() is None


def test_bad_map_is_rejected_once_and_a_fixed_one_accepted(tmp_path, caplog):
    m = tmp_path / "room.yaml"
    m.write_text("v1")
    w = MapWatcher(m, _loader)
    old_sha = w.sha256
    _bump(m, "bad v2")
    w.poll()
    ch = w.poll()
    assert ch is not None and not ch.accepted
    assert "line 1: bad map" in ch.reason
    assert "rejected, keeping the previous map" in caplog.text
    assert w.sha256 == old_sha
    assert w.poll() is None and w.poll() is None  # not retried until it changes again
    _bump(m, "v3")
    w.poll()
    ch = w.poll()
    assert ch is not None and ch.accepted


def test_a_sidecar_file_in_the_folder_counts(tmp_path):
    m = tmp_path / "room.yaml"
    m.write_text("v1")
    (tmp_path / "room.pgm").write_bytes(b"P5 1 1 255 \x00")
    w = MapWatcher(m, _loader)
    _bump(tmp_path / "room.pgm", "P5 1 1 255 \xff")
    w.poll()
    ch = w.poll()
    assert ch is not None and ch.accepted
