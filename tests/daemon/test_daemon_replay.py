"""session_replay on a hand-written log: call order, daemon announcements, damage handling."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from daemon_fakes import FakeNavigator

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
