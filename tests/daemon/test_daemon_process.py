"""The daemon as a real subprocess: notify socket, signals, crash log, faults, bad config.

Each test starts ``python -m uwbnav run`` on a simulated (or test-plugin) config with a
NOTIFY_SOCKET bound here, like systemd would. Timings are measured and printed, never asserted
tightly: the requirement (stop < 2 s) is checked with a generous bound for noisy CI machines.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
LAB = REPO / "maps" / "lab" / "lab.yaml"

pytestmark = pytest.mark.skipif(not LAB.is_file(), reason="maps/lab not in this tree")


def _config(tmp_path: Path, **sections: dict) -> Path:
    doc = {
        "daemon": {"lang": "en", "state_dir": str(tmp_path / "state")},
        "map": {"path": str(LAB), "watch_interval_s": 0.5},
        "uwb": {"backend": "sim", "tag_height_m": 1.7},
        "imu": {"backend": "sim"},
        "buttons": {"backend": "sim"},
        "speech": {"backend": "console"},
        "log": {"dir": str(tmp_path / "logs")},
        "sim": {"seed": 3, "pause_s": 0.5},
    }
    for k, v in sections.items():
        doc.setdefault(k, {}).update(v)
    lines = []
    for sec, body in doc.items():
        lines.append(f"[{sec}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in body.items()]
    p = tmp_path / "config.toml"
    p.write_text("\n".join(lines) + "\n")
    return p


class Daemon:
    """A `uwbnav run` child with a notify socket; collects notify messages."""

    def __init__(self, tmp_path: Path, config: Path, env: dict | None = None, watchdog_usec: int = 400_000):
        self.sock_path = tmp_path / "notify.sock"
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(str(self.sock_path))
        self.sock.settimeout(0.2)
        self.messages: list[tuple[float, str]] = []
        e = dict(os.environ)
        e.update(
            NOTIFY_SOCKET=str(self.sock_path),
            WATCHDOG_USEC=str(watchdog_usec),
            PYTHONPATH=os.pathsep.join([str(HERE), e.get("PYTHONPATH", "")]),
        )
        e.pop("WATCHDOG_PID", None)
        e.update(env or {})
        self.t0 = time.monotonic()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "uwbnav", "run", "--config", str(config)],
            env=e,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=str(tmp_path),
        )
        self.log_dir = tmp_path / "logs"
        self._reading = True
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        # Drain like systemd does: the daemon must never see a full queue from us.
        while self._reading:
            try:
                data = self.sock.recv(4096).decode()
            except TimeoutError:
                continue
            except OSError:
                return
            self.messages.append((time.monotonic() - self.t0, data))

    def wait_for(self, what: str, timeout_s: float = 30.0, count: int = 1) -> float:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            hits = [t for t, m in list(self.messages) if what in m]
            if len(hits) >= count:
                return hits[0]
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        out, err = self.finish(kill=True)
        raise AssertionError(f"no {what!r} x{count} from the daemon; stderr:\n{err}\nstdout:\n{out}")

    def finish(self, kill: bool = False, timeout_s: float = 10.0) -> tuple[str, str]:
        if kill and self.proc.poll() is None:
            self.proc.kill()
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
            raise AssertionError(f"the daemon did not exit within {timeout_s} s; stderr:\n{err}") from None
        finally:
            time.sleep(0.3)  # the reader picks up what was sent last (STOPPING=1)
            self._reading = False
            self._reader.join(1.0)
            self.sock.close()
        return out, err

    def session_log(self) -> Path:
        files = sorted(self.log_dir.glob("session-*.jsonl"))
        assert files, "no session log written"
        return files[-1]

    def lines(self) -> list[dict]:
        out = []
        for raw in self.session_log().read_text().splitlines():
            with contextlib.suppress(json.JSONDecodeError):  # the line being written
                out.append(json.loads(raw))
        return out


def _replay(log: Path, config: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "uwbnav", "replay", str(log), "--config", str(config), "--json", *extra],
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.slow
def test_ready_watchdog_sigterm_and_replay_of_the_log(tmp_path):
    cfg = _config(tmp_path)
    d = Daemon(tmp_path, cfg)
    t_ready = d.wait_for("READY=1")
    d.wait_for("WATCHDOG=1", count=4)  # periodic: every 0.2 s with WATCHDOG_USEC=0.4 s
    time.sleep(2.5)  # let the simulated person pick a destination and start walking
    t_term = time.monotonic()
    d.proc.send_signal(signal.SIGTERM)
    out, err = d.finish(timeout_s=10)
    stop_s = time.monotonic() - t_term
    print(f"READY after {t_ready:.2f} s; SIGTERM -> exit in {stop_s:.2f} s (requirement: < 2 s)")
    assert d.proc.returncode == 0, err
    assert stop_s < 5.0  # the requirement is 2 s; CI machines are noisy
    msgs = [m for _t, m in d.messages]
    assert msgs[0].startswith("READY=1")
    assert msgs[-1] == "STOPPING=1"
    assert "say [en] ready:" in out  # console speech
    lines = d.lines()
    assert lines[-1]["type"] == "status" and lines[-1]["detail"] == "SIGTERM"  # flushed and closed
    said = [x for x in lines if x["type"] == "say"]
    assert len(said) >= 2

    r = _replay(d.session_log(), cfg, "--verify")
    assert r.returncode == 0, r.stderr
    events = [json.loads(x) for x in r.stdout.splitlines()]
    says = [e for e in events if e["type"] == "say"]
    assert says == [{"t": s["t"], "type": "say", "command": s["command"], "text": s["text"]} for s in said]
    assert all(set(e) == {"t", "type", "command", "text"} for e in says)
    r2 = _replay(d.session_log(), cfg)
    assert r2.stdout == r.stdout  # deterministic


@pytest.mark.slow
def test_sigkill_leaves_a_log_that_replay_reads(tmp_path):
    cfg = _config(tmp_path)
    d = Daemon(tmp_path, cfg)
    d.wait_for("READY=1")
    time.sleep(1.5)
    d.proc.send_signal(signal.SIGKILL)
    d.finish()
    log = d.session_log()
    n_lines = len(log.read_text().splitlines())
    assert n_lines > 20
    with log.open("a") as fh:
        fh.write('{"t": 99.0, "type": "range", "anch')  # what a power cut mid-write leaves
    r = _replay(log, cfg)
    assert r.returncode == 0, r.stderr
    assert "last line is cut off" in r.stderr
    assert any(json.loads(x)["type"] == "say" for x in r.stdout.splitlines())


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["raise", "silent"])
def test_a_source_that_fails_mid_run_is_recovered(tmp_path, fault):
    cfg = _config(
        tmp_path,
        uwb={"backend": "daemon_fakes:flaky_uwb", "stale_after_s": 1.0},
        imu={"backend": "daemon_fakes:steady_imu"},
        buttons={"backend": "none"},
    )
    d = Daemon(tmp_path, cfg, env={"UWBNAV_TEST_FAULT": fault, "UWBNAV_TEST_FAULT_AFTER_S": "1.0"})
    d.wait_for("READY=1")
    deadline = time.monotonic() + 20
    recovered = False
    while time.monotonic() < deadline and not recovered:
        time.sleep(0.3)
        lines = d.lines()
        src = [x for x in lines if x["type"] == "source" and x["source"] == "uwb"]
        states = [x["state"] for x in src]
        fault_i = next((i for i, x in enumerate(lines) if x["type"] == "source"), None)
        after = [x for x in lines[fault_i:] if x["type"] == "range"] if fault_i is not None else []
        if fault == "raise":
            recovered = "error" in states and len(after) > 10
        else:
            recovered = "lost" in states and "ok" in states and len(after) > 10
    d.proc.send_signal(signal.SIGTERM)
    _out, err = d.finish()
    assert recovered, f"states={states}\n{err}"
    assert d.proc.returncode == 0, err
    wd = [t for t, m in d.messages if m == "WATCHDOG=1"]
    assert len(wd) > 5  # the loop kept pinging through the fault: no restart by systemd
    if fault == "raise":
        assert "Input/output error (test fault)" in err
    else:
        said = [x["command"] for x in d.lines() if x["type"] == "say"]
        assert said.count("position_lost") == 1  # announced once
        assert "position_back" in said


def test_bad_config_exits_2_with_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(f'[map]\npath = "{LAB}"\n[uwb]\nbaud = "fast"\n')
    r = subprocess.run(
        [sys.executable, "-m", "uwbnav", "run", "--config", str(p)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "uwb.baud = 'fast'" in lines[0] and str(p) in lines[0]


def test_missing_map_exits_2(tmp_path):
    p = _config(tmp_path, map={"path": str(tmp_path / "nope.yaml")})
    r = subprocess.run(
        [sys.executable, "-m", "uwbnav", "run", "--config", str(p)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "nope.yaml" in r.stderr
