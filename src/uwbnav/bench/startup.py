"""``uwbnav bench startup``: how long ``uwbnav --help`` takes, and ``uwbnav run`` to the ready beep.

* ``help_s``: wall time of ``uwbnav --help`` as a user runs it (the console script beside this
  Python, else ``python -m uwbnav``); target 0.3 s. ``python_s`` is the bare interpreter
  (``python -c pass``) for comparison: what no import work can save.
* ``imports_s``: ``python -c`` importing what ``uwbnav run`` loads before it builds the daemon
  (the config, the wiring, and through it positioning, planning, guidance, speech).
* ``ready_s``: from starting ``python -m uwbnav run`` on simulated hardware in the bundled lab map
  (console speech, no status page) to ``READY=1`` on its notify socket, the way systemd sees it.
  The daemon sends ``READY=1`` right after the ready earcon has played (``App._announce_ready``),
  so this is the wait from power-on of the service to the wearer's beep, minus the boot itself.
  ``stop_s``: SIGTERM to exit (the requirement: under 2 s).

Each figure is the median, min and max over a few runs (``quick``: fewer). Nothing here is
asserted by the tests: the machine's load moves these figures.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

#: How long a start may take before the run counts as failed (a Pi 4 on a cold SD card: ~10 s).
READY_TIMEOUT_S = 120.0
#: How long a stop may take before the daemon is killed.
STOP_TIMEOUT_S = 15.0


def spread(values: list[float]) -> dict[str, Any]:
    """``{"median", "min", "max", "runs"}`` of ``values`` (seconds, 3 decimals)."""
    return {
        "median": round(statistics.median(values), 3),
        "min": round(min(values), 3),
        "max": round(max(values), 3),
        "runs": len(values),
    }


def help_command() -> list[str]:
    """``uwbnav --help`` as installed: the console script beside this interpreter, else ``-m``."""
    script = Path(sys.executable).parent / "uwbnav"
    return [str(script), "--help"] if script.is_file() else [sys.executable, "-m", "uwbnav", "--help"]


def _wall(cmd: list[str], env: dict[str, str] | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, env=env, timeout=120
    )
    return time.perf_counter() - t0


def sim_config(folder: Path) -> Path:
    """A daemon config on simulated hardware in the bundled lab map, writing only into ``folder``."""
    from uwbnav.planning.mapfile import bundled_map

    doc = {
        "daemon": {"lang": "en", "state_dir": str(folder / "state")},
        "map": {"path": str(bundled_map("lab")), "watch": False},
        "uwb": {"backend": "sim", "tag_height_m": 1.7},
        "imu": {"backend": "sim"},
        "buttons": {"backend": "sim"},
        "speech": {"backend": "console"},
        "log": {"dir": str(folder / "logs")},
    }
    lines = []
    for section, body in doc.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in body.items()]
    path = folder / "sim.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def run_to_ready(config: Path, folder: Path) -> tuple[float, float]:
    """Start ``uwbnav run``; seconds to ``READY=1`` and from SIGTERM to exit. :raises RuntimeError:"""
    sock_path = folder / f"notify-{os.getpid()}-{time.monotonic_ns()}.sock"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(str(sock_path))
    env = dict(os.environ, NOTIFY_SOCKET=str(sock_path), PYTHONUNBUFFERED="1")
    for k in ("WATCHDOG_USEC", "WATCHDOG_PID", "JOURNAL_STREAM"):
        env.pop(k, None)
    try:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "uwbnav", "run", "--config", str(config)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=env,
            cwd=str(folder),
        )
        try:
            ready_s = _wait_ready(sock, proc, t0)
            t1 = time.perf_counter()
            proc.send_signal(signal.SIGTERM)
            proc.wait(timeout=STOP_TIMEOUT_S)
            return ready_s, time.perf_counter() - t1
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            if proc.stderr is not None:
                proc.stderr.close()
    finally:
        sock.close()
        sock_path.unlink(missing_ok=True)


def _wait_ready(sock: socket.socket, proc: subprocess.Popen, t0: float) -> float:
    sock.settimeout(0.05)
    while time.perf_counter() - t0 < READY_TIMEOUT_S:
        try:
            msg = sock.recv(4096).decode(errors="replace")
        except TimeoutError:
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace").strip() if proc.stderr else ""
                raise RuntimeError(
                    f"uwbnav run exited ({proc.returncode}) before READY=1: {err[-300:]}"
                ) from None
            continue
        if "READY=1" in msg.split("\n"):
            return time.perf_counter() - t0
    raise RuntimeError(f"uwbnav run sent no READY=1 within {READY_TIMEOUT_S:.0f} s")


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark; ``quick`` takes fewer runs of each."""
    n_help = 3 if quick else 10
    n_ready = 1 if quick else 3
    out: dict[str, Any] = {"machine": machine()}
    out["python_s"] = spread([_wall([sys.executable, "-c", "pass"]) for _ in range(n_help)])
    out["help_s"] = spread([_wall(help_command()) for _ in range(n_help)])
    imports = "import uwbnav.cli.run, uwbnav.daemon.wiring, uwbnav.daemon.navigator, uwbnav.positioning"
    out["imports_s"] = spread([_wall([sys.executable, "-c", imports]) for _ in range(n_ready)])
    with tempfile.TemporaryDirectory(prefix="uwbnav-bench-startup-") as tmp:
        folder = Path(tmp)
        config = sim_config(folder)
        times = [run_to_ready(config, folder) for _ in range(n_ready)]
    out["ready_s"] = spread([r for r, _ in times])
    out["stop_s"] = spread([s for _, s in times])
    return out


def machine() -> str:
    """CPU model and count, for the figures' context (``/proc/cpuinfo`` on Linux)."""
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("model name", "Model"):
                model = value.strip()
                break
    except OSError:
        pass
    import platform

    return f"{model or platform.processor() or platform.machine()}, {os.cpu_count()} CPUs"
