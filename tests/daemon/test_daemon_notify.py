"""sd_notify: datagrams to a path or abstract socket, no-op without NOTIFY_SOCKET."""

from __future__ import annotations

import os
import socket

import pytest

from uwbnav.daemon.notify import Notifier


@pytest.fixture
def dgram(tmp_path):
    path = tmp_path / "notify.sock"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(str(path))
    s.settimeout(1.0)
    yield s, str(path)
    s.close()


def test_no_socket_is_a_noop():
    n = Notifier(env={})
    assert not n.enabled
    assert n.ready() is False
    assert n.watchdog() is False
    assert n.watchdog_interval_s is None
    assert n.sent == []


def test_ready_and_watchdog_reach_a_path_socket(dgram):
    s, path = dgram
    n = Notifier(env={"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "4000000"})
    assert n.enabled
    assert n.watchdog_interval_s == pytest.approx(2.0)
    assert n.ready(status="ready")
    assert s.recv(4096) == b"READY=1\nSTATUS=ready"
    assert n.watchdog()
    assert s.recv(4096) == b"WATCHDOG=1"
    assert n.stopping()
    assert s.recv(4096) == b"STOPPING=1"
    n.close()


def test_abstract_namespace_socket():
    name = f"uwbnav-test-{os.getpid()}"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(b"\0" + name.encode())
    s.settimeout(1.0)
    try:
        n = Notifier(env={"NOTIFY_SOCKET": "@" + name})
        assert n.ready()
        assert s.recv(64) == b"READY=1"
    finally:
        s.close()


def test_watchdog_of_another_pid_is_ignored(dgram):
    _s, path = dgram
    n = Notifier(env={"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "1000000", "WATCHDOG_PID": "1"})
    assert n.watchdog_interval_s is None


def test_send_error_is_logged_not_raised(tmp_path, caplog):
    n = Notifier(env={"NOTIFY_SOCKET": str(tmp_path / "nobody-listens")})
    assert n.ready() is False
    assert "sd_notify" in caplog.text


def test_garbage_values_are_ignored():
    n = Notifier(env={"NOTIFY_SOCKET": "relative/path", "WATCHDOG_USEC": "soon"})
    assert not n.enabled
    assert n.watchdog_interval_s is None


def test_a_full_receiver_queue_never_blocks(dgram):
    _s, path = dgram  # bound but never read
    n = Notifier(env={"NOTIFY_SOCKET": path})
    results = [n.watchdog() for _ in range(2000)]
    assert results[0] is True
    assert n.dropped > 0 and results[-1] is False
