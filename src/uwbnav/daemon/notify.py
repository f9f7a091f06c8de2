"""The systemd notification protocol (sd_notify(3)) in a few lines, with no dependency.

One ``AF_UNIX``/``SOCK_DGRAM`` datagram of newline-separated ``KEY=VALUE`` lines goes to the path
in ``$NOTIFY_SOCKET``; a leading ``@`` names the Linux abstract namespace. Without the variable
(not started by systemd, or a test) every call is a cheap no-op, so the daemon never needs to know
how it was started.
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Mapping

log = logging.getLogger(__name__)


class Notifier:
    """Sends READY/WATCHDOG/STATUS/STOPPING to systemd; inert without ``NOTIFY_SOCKET``."""

    def __init__(self, env: Mapping[str, str] | None = None) -> None:
        env = os.environ if env is None else env
        self._address = _address(env.get("NOTIFY_SOCKET", ""))
        self._watchdog_usec = _watchdog_usec(env)
        self._sock: socket.socket | None = None
        self.sent: list[str] = []  # what was sent, for `check` and tests
        self.dropped = 0

    @property
    def enabled(self) -> bool:
        """True when a notification socket is configured."""
        return self._address is not None

    @property
    def watchdog_interval_s(self) -> float | None:
        """How often to send ``WATCHDOG=1``: half of ``WATCHDOG_USEC`` (sd_watchdog_enabled(3)), or None."""
        if self._watchdog_usec is None:
            return None
        return self._watchdog_usec / 2e6

    def send(self, *lines: str) -> bool:
        """Send one datagram made of ``lines``; returns False when there is nowhere to send it.

        A send error is logged, never raised: losing a notification must not stop guidance.
        """
        if self._address is None:
            return False
        payload = "\n".join(lines).encode("utf-8")
        try:
            if self._sock is None:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
                # Never block the event loop on a reader that does not drain its queue.
                self._sock.setblocking(False)
            self._sock.sendto(payload, self._address)
        except BlockingIOError:
            self.dropped += 1
            if self.dropped == 1:
                log.warning("sd_notify to %r: the receiver is not reading; message dropped", self._address)
            return False
        except OSError as e:
            log.warning("sd_notify to %r failed: %s", self._address, e)
            return False
        self.sent.extend(lines)
        return True

    def ready(self, status: str = "") -> bool:
        """Start-up finished (``READY=1``), with an optional status line."""
        return self.send("READY=1", *((f"STATUS={status}",) if status else ()))

    def watchdog(self) -> bool:
        """Keep-alive ping (``WATCHDOG=1``)."""
        return self.send("WATCHDOG=1")

    def status(self, text: str) -> bool:
        """Free-text state shown by ``systemctl status``."""
        return self.send(f"STATUS={text}")

    def stopping(self) -> bool:
        """Shutdown has begun (``STOPPING=1``)."""
        return self.send("STOPPING=1")

    def close(self) -> None:
        """Close the socket; idempotent."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def _address(raw: str) -> str | bytes | None:
    if not raw:
        return None
    if raw.startswith("@"):
        return b"\0" + raw[1:].encode("utf-8")  # abstract namespace
    if raw.startswith("/"):
        return raw
    log.warning("ignoring NOTIFY_SOCKET=%r: not a path or an abstract (@) name", raw)
    return None


def _watchdog_usec(env: Mapping[str, str]) -> int | None:
    raw = env.get("WATCHDOG_USEC", "")
    if not raw:
        return None
    pid = env.get("WATCHDOG_PID", "")
    if pid and pid.isdigit() and int(pid) != os.getpid():
        return None  # the watchdog belongs to another process (e.g. a wrapper script)
    try:
        usec = int(raw)
    except ValueError:
        log.warning("ignoring WATCHDOG_USEC=%r: not an integer", raw)
        return None
    return usec if usec > 0 else None
