"""Slow-loris and idle stream readers against a real ``uwbnav run`` sim daemon (issue 14).

200 half-open connections and 10 stream readers that never read, held while the simulated
person walks. What is asserted: the daemon keeps answering, its session log is complete
(every line JSON, ticks and fixes throughout, the final ``stopped`` line) and replays to what
was spoken. Tick spacing is printed, not asserted (timing assertions are flaky on CI); the
full-size measurement (1,000 / 50) is the ``abuse`` figure of ``uwbnav bench web``.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import signal
import socket
import statistics
import sys
import time
import urllib.request
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "daemon"))
from test_daemon_process import Daemon, _config, _replay  # noqa: E402

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _open(port: int, data: bytes, rcvbuf: int = 0) -> socket.socket | None:
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(5)
    try:
        s.connect(("127.0.0.1", port))
        s.sendall(data)
    except OSError:
        s.close()
        return None
    return s


def _get_state(port: int) -> dict:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=10) as r:
        return json.loads(r.read())


def test_slow_loris_and_idle_streams_leave_guidance_and_the_log_alone(tmp_path):
    port = _free_port()
    cfg = _config(tmp_path, status_page={"enabled": True, "port": port})
    d = Daemon(tmp_path, cfg)
    d.wait_for("READY=1")
    held: list[socket.socket] = []
    try:
        for _ in range(10):
            s = _open(port, b"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", rcvbuf=4096)
            if s is not None:
                held.append(s)
        time.sleep(0.5)  # the streams are up (requests in progress) before the flood starts
        for _ in range(200):
            s = _open(port, b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            if s is not None:
                held.append(s)
        answered = 0
        for _ in range(6):  # a real browser's request during the flood
            state = _get_state(port)
            assert state["mode"] == "live"
            answered += 1
            time.sleep(0.5)
        stats = _get_state(port)["stats"]
    finally:
        for s in held:
            with contextlib.suppress(OSError):
                s.close()
    assert answered == 6
    assert stats["conn_open"] <= 64 and stats["conn_evicted"] > 0
    assert 1 <= stats["clients"] <= 8  # the idle readers hold at most their per-peer share
    d.proc.send_signal(signal.SIGTERM)
    _out, err = d.finish()
    assert d.proc.returncode == 0, err
    assert "Traceback" not in err
    raw = d.session_log().read_text().splitlines()
    lines = [json.loads(x) for x in raw]  # every line is whole
    assert lines[-1]["type"] == "status" and lines[-1]["detail"] == "SIGTERM"
    ticks = [x["t"] for x in lines if x["type"] == "tick"]
    assert len(ticks) > 20 and sum(x["type"] == "fix" for x in lines) > 10
    gaps = sorted(b - a for a, b in itertools.pairwise(ticks))
    print(
        f"tick spacing under abuse: median {statistics.median(gaps) * 1000:.1f} ms, "
        f"p99 {gaps[int(0.99 * (len(gaps) - 1))] * 1000:.1f} ms; status page stats {stats}"
    )
    r = _replay(d.session_log(), cfg, "--verify")
    assert r.returncode == 0, r.stderr
