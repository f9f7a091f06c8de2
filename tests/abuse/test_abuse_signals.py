"""SIGHUP reloads, never kills (issue 14): against a real ``uwbnav run`` on simulated hardware.

The daemon is ``uwbnav run --config examples/sim.toml`` as a user starts it, with its state and
log directories pointed into ``tmp_path`` the way systemd points them ($STATE_DIRECTORY,
$LOGS_DIRECTORY). Nothing here asserts timing.
"""

from __future__ import annotations

import json
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "daemon"))
from test_daemon_process import Daemon, _replay  # noqa: E402

SIM = REPO / "examples" / "sim.toml"

pytestmark = [pytest.mark.slow, pytest.mark.skipif(not SIM.is_file(), reason="examples/sim.toml absent")]


def _env(tmp_path: Path) -> dict[str, str]:
    return {"STATE_DIRECTORY": str(tmp_path / "state"), "LOGS_DIRECTORY": str(tmp_path / "logs")}


def _wait_lines(d: Daemon, cond, timeout_s: float = 30.0) -> list[dict]:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        lines = d.lines() if list(d.log_dir.glob("session-*.jsonl")) else []
        if cond(lines):
            return lines
        if d.proc.poll() is not None:
            break
        time.sleep(0.1)
    _out, err = d.finish(kill=True)
    raise AssertionError(f"condition not met; daemon rc={d.proc.returncode}; stderr:\n{err}")


def test_sighup_mid_trip_reloads_and_the_trip_goes_on(tmp_path):
    d = Daemon(tmp_path, SIM, env=_env(tmp_path))
    d.wait_for("READY=1")
    _wait_lines(d, lambda ls: any(x["type"] == "plan" for x in ls))  # a trip is under way
    d.proc.send_signal(signal.SIGHUP)
    lines = _wait_lines(d, lambda ls: any(x["type"] == "reload" for x in ls))
    d.proc.send_signal(signal.SIGHUP)  # twice: still no harm
    _wait_lines(d, lambda ls: sum(x["type"] == "reload" for x in ls) == 2)
    n_reload = next(i for i, x in enumerate(lines) if x["type"] == "reload")
    # The trip goes on: ticks, fixes and guidance after the reload, no cancel, no stop.
    lines = _wait_lines(
        d,
        lambda ls: (
            sum(x["type"] == "fix" for x in ls[n_reload:]) > 20
            and sum(x["type"] == "tick" for x in ls[n_reload:]) > 20
        ),
    )
    assert d.proc.poll() is None, "SIGHUP killed the daemon"
    after = lines[n_reload:]
    assert not any(x["type"] == "status" and x.get("source") in ("daemon", "navigation") for x in after)
    assert not any(x["type"] == "plan" and x.get("reason") == "unreachable" for x in after)
    reload_line = lines[n_reload]
    assert reload_line["map"] == "unchanged" and reload_line["config_error"] == ""
    assert reload_line["applied"] == [] and reload_line["needs_restart"] == []
    d.proc.send_signal(signal.SIGTERM)
    _out, err = d.finish()
    assert d.proc.returncode == 0, err
    assert "SIGHUP: reloading the map and the config" in err
    assert d.lines()[-1]["detail"] == "SIGTERM"
    # The reload lines do not disturb replay: it still speaks what the helmet spoke.
    r = _replay(d.session_log(), SIM, "--verify")
    assert r.returncode == 0, r.stderr


def test_sighup_applies_live_keys_names_restart_keys_and_survives_bad_files(tmp_path):
    maps = tmp_path / "maps"
    shutil.copytree(REPO / "maps" / "lab", maps / "lab")
    cfg = tmp_path / "sim.toml"
    text = SIM.read_text().replace("../maps/lab/lab.yaml", str(maps / "lab" / "lab.yaml"))
    text = text.replace("watch = true", "watch = false")  # only SIGHUP reloads the map
    cfg.write_text(text)
    d = Daemon(tmp_path, cfg, env=_env(tmp_path))
    d.wait_for("READY=1")
    _wait_lines(d, lambda ls: any(x["type"] == "plan" for x in ls))

    # 1. a config that does not load: rejected as a whole, the daemon runs on
    cfg.write_text(text + "\n[nonsense]\nx = 1\n")
    d.proc.send_signal(signal.SIGHUP)
    _wait_lines(d, lambda ls: sum(x["type"] == "reload" for x in ls) == 1)
    # 2. one live key and one restart key
    cfg.write_text(text.replace("max_file_mb = 20", "max_file_mb = 10").replace('lang = "en"', 'lang = "vi"'))
    # 3. and a changed map file (a comment added to the sidecar: new contents, same map)
    side = maps / "lab" / "lab.nav.yaml"
    side.write_text(side.read_text() + "# edited\n")
    d.proc.send_signal(signal.SIGHUP)
    lines = _wait_lines(d, lambda ls: sum(x["type"] == "reload" for x in ls) == 2)
    first, second = [x for x in lines if x["type"] == "reload"]
    assert "nonsense" in first["config_error"] and first["applied"] == []
    assert second["applied"] == ["log.max_file_mb"] and second["needs_restart"] == ["daemon.lang"]
    assert second["map"] == "reloaded"
    assert any(x["type"] == "map" and x["state"] == "reloaded" for x in lines)
    assert d.proc.poll() is None
    d.proc.send_signal(signal.SIGTERM)
    _out, err = d.finish()
    assert d.proc.returncode == 0, err
    assert "config not reloaded" in err and "nonsense" in err
    restart = [x for x in err.splitlines() if "needs a restart" in x]
    assert len(restart) == 1 and "daemon.lang" in restart[0]
    assert any("log.max_file_mb = 10" in x and "applied" in x for x in err.splitlines())
    json.dumps(lines)  # every line stayed JSON
