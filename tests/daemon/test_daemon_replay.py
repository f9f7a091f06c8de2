"""session_replay on a hand-written log: call order, daemon announcements, damage handling."""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
from pathlib import Path

import pytest
from daemon_fakes import FakeNavigator

from uwbnav.cli.main import main
from uwbnav.daemon.session_replay import replay

REPO = Path(__file__).resolve().parents[2]


def _log(tmp_path, lines, tail=""):
    p = tmp_path / "s.jsonl"
    p.write_text("".join(json.dumps(x) + "\n" for x in lines) + tail)
    return p


def test_calls_are_repeated_in_order_and_outputs_not_fed(tmp_path):
    lines = [
        {"t": 0.0, "type": "session", "part": 0},
        {"t": 0.1, "type": "ready"},
        {"t": 0.1, "type": "say", "command": "ready", "text": "Ready."},
        *({"t": 0.2 + i * 0.01, "type": "range", "anchor": "A1", "range_m": 2.0} for i in range(10)),
        {"t": 0.3, "type": "say", "command": "go_straight", "text": "Go straight."},
        {"t": 0.4, "type": "tick"},
        {"t": 0.5, "type": "source", "source": "uwb", "state": "lost", "detail": "x"},
        {"t": 0.5, "type": "fix", "x": 1.0, "y": 2.0},
        {"t": 0.6, "type": "weird_future_type"},
    ]
    warns: list[str] = []
    nav = FakeNavigator()
    out = list(replay([_log(tmp_path, lines, tail='{"t": 0.7, "ty')], nav, warn=warns.append))
    assert [c[0] for c in nav.calls] == ["feed"] * 10 + ["tick"]
    assert [getattr(r, "command", None) for r in out] == ["ready", "go_straight", "position_lost"]
    assert len(warns) == 1 and "last line is cut off" in warns[0]


def test_plain_range_log_gets_a_final_tick(tmp_path):
    p = _log(
        tmp_path, [{"t": 1.0, "anchor": "A1", "range_m": 2.0}, {"t": 2.5, "anchor": "A2", "range_m": 3.0}]
    )
    nav = FakeNavigator()
    list(replay([p], nav))
    assert nav.calls[-1] == ("tick", 2.5)


def test_a_damaged_middle_line_is_reported_with_its_number(tmp_path):
    p = tmp_path / "s.jsonl"
    p.write_text(
        '{"t": 0.1, "anchor": "A1", "range_m": 1}\nnot json\n{"t": 0.2, "anchor": "A1", "range_m": 1}\n'
    )
    warns: list[str] = []
    nav = FakeNavigator()
    list(replay([p], nav, warn=warns.append))
    assert warns == [f"{p}:2: not valid JSON (Expecting value); line skipped"]
    assert len([c for c in nav.calls if c[0] == "feed"]) == 2


def test_a_navigator_failure_is_skipped_like_the_daemon_does(tmp_path):
    nav = FakeNavigator()
    nav.raise_on_anchor = "BAD"
    p = _log(
        tmp_path, [{"t": 0.1, "anchor": "BAD", "range_m": 1.0}, {"t": 0.2, "anchor": "A1", "range_m": 1.0}]
    )
    warns: list[str] = []
    list(replay([p], nav, warn=warns.append))
    assert len(warns) == 1 and f"{p}:1: the navigator failed (RuntimeError: navigator bug)" in warns[0]
    assert [c[1].anchor for c in nav.calls if c[0] == "feed"] == ["BAD", "A1"]  # and it went on


def test_time_going_back_is_clamped_for_the_navigator(tmp_path):
    p = _log(tmp_path, [{"t": t, "anchor": "A1", "range_m": 1.0} for t in (1.0, 2.0, 1.5, 3.0)])
    warns: list[str] = []
    nav = FakeNavigator()
    list(replay([p], nav, warn=warns.append))
    assert [c[1].t for c in nav.calls if c[0] == "feed"] == [1.0, 2.0, 2.0, 3.0]
    assert len(warns) == 1 and f"{p}:3: time goes back" in warns[0]


def test_a_file_without_one_usable_line_is_bad_input(tmp_path, capsys):
    from uwbnav.errors import LogFormatError

    p = tmp_path / "notes.txt"
    p.write_text("this is not a log\n")
    with pytest.raises(LogFormatError, match="no usable JSON Lines records"):
        list(replay([p], FakeNavigator(), warn=lambda m: None))
    assert main(["replay", str(p), "--config", str(REPO / "examples" / "sim.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("uwbnav replay: error: ") and "no usable JSON Lines records" in err[-1]


def test_a_log_recorded_with_another_config_is_flagged(tmp_path):
    p = _log(
        tmp_path,
        [
            {"t": 0.0, "type": "session", "config": "/etc/uwbnav/config.toml", "config_sha256": "a" * 64},
            {"t": 0.1, "anchor": "A1", "range_m": 1.0},
        ],
    )
    warns: list[str] = []
    list(replay([p], FakeNavigator(), warn=warns.append, config_sha256="b" * 64))
    assert len(warns) == 1 and "recorded with a different config (/etc/uwbnav/config.toml)" in warns[0]
    warns.clear()
    list(replay([p], FakeNavigator(), warn=warns.append, config_sha256="a" * 64))
    assert warns == []


def test_check_on_the_sim_config_is_all_ok():
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "uwbnav",
            "check",
            "--config",
            str(REPO / "examples" / "sim.toml"),
            "--seconds",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ok    uwb" in r.stdout and "ok    map" in r.stdout


def test_check_fails_when_a_source_gives_nothing(tmp_path):
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[map]\npath = "{REPO / "maps/lab/lab.yaml"}"\n[uwb]\nbackend = "replay"\nreplay_path = "{empty}"\n'
        '[imu]\nbackend = "sim"\n[buttons]\nbackend = "none"\n[speech]\nbackend = "console"\n'
        f'[daemon]\nstate_dir = "{tmp_path}"\n'
    )
    r = subprocess.run(
        [sys.executable, "-m", "uwbnav", "check", "--config", str(cfg), "--seconds", "0.5"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1
    assert "FAIL  uwb" in r.stdout


def test_check_prints_each_item_as_soon_as_it_is_checked(tmp_path):
    # Three simulated sources, listened to for 2 s each: the map's line is written (and flushed)
    # on its own long before the sources are done, not everything at once at the end.
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[map]\npath = "{REPO / "maps/lab/lab.yaml"}"\n[uwb]\nbackend = "sim"\n[imu]\nbackend = "sim"\n'
        f'[buttons]\nbackend = "sim"\n[speech]\nbackend = "console"\n[daemon]\nstate_dir = "{tmp_path}"\n'
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # as under systemd
    proc = subprocess.Popen(
        [sys.executable, "-m", "uwbnav", "check", "--config", str(cfg), "--seconds", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    try:
        first = b""
        while not first.endswith(b"\n"):
            chunk = os.read(proc.stdout.fileno(), 1 << 16)
            assert chunk, "check ended without a line"
            first += chunk
        more_at_once = select.select([proc.stdout], [], [], 0.2)[0]
        rest, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    first_text = first.decode()
    assert first_text.startswith("ok    map") and first_text.count("\n") == 1, first_text + err.decode()
    assert not more_at_once  # the uwb source was still being listened to
    assert [ln.split()[1] for ln in rest.decode().splitlines()][:3] == ["uwb", "imu", "buttons"]
    assert proc.returncode == 0, err.decode()


# ---------------------------------------------------------------- the files the header recorded


def _recorded_session(tmp_path, config_text=None, header_config=None):
    """A config in tmp_path and a session log whose header is the daemon's for it."""
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import session_header

    cfg = tmp_path / "cfg" / "helmet.toml"
    cfg.parent.mkdir(exist_ok=True)
    cfg.write_text(config_text or f'[map]\npath = "{REPO / "maps/lab/lab.yaml"}"\n')
    head = {"t": 0.0, "type": "session", "part": 0, **session_header(load_config(cfg))}
    if header_config is not None:
        head["config"] = header_config
    ranges = [{"t": 0.1 * i, "anchor": a, "range_m": 3.0} for i in range(1, 20) for a in ("A1", "A2", "A3")]
    return _log(tmp_path, [head, *ranges]), cfg


def _replay_cli(capsys, *argv):
    rc = main(["replay", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_replay_takes_the_config_from_the_session_header(tmp_path, capsys):
    log, cfg = _recorded_session(tmp_path)
    rc, out, err = _replay_cli(capsys, str(log), "--json")
    assert rc == 0, err
    assert f"config {cfg}" in err and "lab.yaml" in err
    assert all(json.loads(x)["type"] for x in out.splitlines())


def test_the_daemon_records_an_absolute_config_path(tmp_path, monkeypatch):
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import session_header

    _log_path, cfg = _recorded_session(tmp_path)
    monkeypatch.chdir(cfg.parent)
    head = session_header(load_config(cfg.name))
    assert head["config"] == str(cfg) and Path(head["map"]).is_absolute()


def test_a_relative_recorded_config_is_found_beside_the_log(tmp_path, capsys):
    log, cfg = _recorded_session(tmp_path, header_config="cfg/helmet.toml")
    rc, _out, err = _replay_cli(capsys, str(log))  # the cwd is elsewhere: found from the log's folder
    assert rc == 0, err
    log2, _ = _recorded_session(tmp_path, header_config="/on/the/pi/helmet.toml")
    (tmp_path / "helmet.toml").write_text(cfg.read_text())  # copied next to the log
    rc, _out, err = _replay_cli(capsys, str(log2))
    assert rc == 0, err
    assert f"config {tmp_path / 'helmet.toml'}" in err


def test_a_missing_recorded_config_is_one_line_exit_2(tmp_path, capsys):
    log, cfg = _recorded_session(tmp_path)
    cfg.unlink()
    rc, _out, err = _replay_cli(capsys, str(log))
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert str(cfg) in err and "is not there" in err and "--config PATH" in err


def test_a_range_log_without_config_is_one_line_exit_2(tmp_path, capsys):
    p = _log(tmp_path, [{"t": 0.1, "anchor": "A1", "range_m": 1.0}])
    rc, _out, err = _replay_cli(capsys, str(p))
    assert rc == 2 and "no session header" in err and "--config PATH" in err
    assert len(err.strip().splitlines()) == 1


def test_a_changed_config_is_refused_unless_allowed_and_verify_fails_on_it(tmp_path, capsys):
    log, cfg = _recorded_session(tmp_path)
    cfg.write_text(cfg.read_text() + "# edited since the run\n")
    for extra in ([], ["--verify"]):
        rc, _out, err = _replay_cli(capsys, str(log), *extra)
        assert rc == 2 and "is not the one the session was recorded with" in err, err
        assert "--allow-changed" in err and len(err.strip().splitlines()) == 1
    other = tmp_path / "other.toml"
    other.write_text(f'[map]\npath = "{REPO / "maps/lab/lab.yaml"}"\n[daemon]\nlang = "vi"\n')
    rc, _out, err = _replay_cli(capsys, str(log), "--config", str(other), "--verify")
    assert rc == 2 and str(other) in err  # a flag's config is checked the same way
    rc, _out, err = _replay_cli(capsys, str(log), "--verify", "--allow-changed")
    assert rc == 0, err
    assert "recorded with a different config" in err  # still said, once


def test_a_map_flag_overrides_the_config_map_and_is_checked(tmp_path, capsys):
    log, _cfg = _recorded_session(tmp_path)
    rc, _out, err = _replay_cli(capsys, str(log), "--map", "lab")  # the same map, named
    assert rc == 0, err
    rc, _out, err = _replay_cli(capsys, str(log), "--map", "clinic")
    assert rc == 2 and "clinic.yaml is not the one the session was recorded with" in err
    rc, _out, err = _replay_cli(capsys, str(log), "--map", "clinic", "--allow-changed")
    assert rc == 0, err
    assert "the map changed since this session was recorded" in err
