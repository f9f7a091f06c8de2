"""The unit file: `systemd-analyze verify` clean, `security --offline` exposure <= 2.0, install script parses."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
UNIT = REPO / "systemd" / "uwbnav.service"

needs_analyze = pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze absent")


def _unit_copy(tmp_path: Path) -> Path:
    # verify fails when ExecStart does not exist: point it at this interpreter, keep the rest.
    text = UNIT.read_text()
    text, n = re.subn(r"^ExecStart=\S+", f"ExecStart={sys.executable}", text, flags=re.M)
    assert n == 1
    p = tmp_path / "uwbnav.service"
    p.write_text(text)
    return p


def test_unit_has_what_the_daemon_relies_on():
    text = UNIT.read_text()
    for line in (
        "Type=notify",
        "WatchdogSec=10",
        "Restart=on-failure",
        "User=uwbnav",
        "SupplementaryGroups=gpio i2c spi dialout audio",
        "DevicePolicy=closed",
        "NoNewPrivileges=yes",
        "ProtectSystem=strict",
        "ExecStart=/opt/uwbnav/venv/bin/python -m uwbnav run --config /etc/uwbnav/config.toml",
    ):
        assert re.search(rf"^{re.escape(line)}$", text, re.M), line
    assert not re.search(r"^PrivateDevices=yes", text, re.M)  # would hide gpiochip, i2c, spidev, tty and snd
    for dev in ("gpiochip", "i2c", "spi", "ttyAMA", "ttyUSB", "ttyACM", "alsa"):
        assert f"DeviceAllow=char-{dev} rw" in text


@needs_analyze
def test_systemd_analyze_verify_is_clean(tmp_path):
    p = _unit_copy(tmp_path)
    r = subprocess.run(["systemd-analyze", "verify", str(p)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "", r.stderr  # unknown keys only warn: fail on any output


@needs_analyze
def test_systemd_analyze_security_exposure_at_most_2(tmp_path):
    p = _unit_copy(tmp_path)
    r = subprocess.run(
        ["systemd-analyze", "security", "--offline=true", str(p)], capture_output=True, text=True, timeout=60
    )
    m = re.search(r"Overall exposure level for \S+: (\d+(?:\.\d+)?)", r.stdout + r.stderr)
    assert m, r.stdout + r.stderr
    exposure = float(m.group(1))
    print(f"systemd-analyze security exposure: {exposure}")
    assert exposure <= 2.0


def test_install_script_parses():
    r = subprocess.run(["bash", "-n", str(REPO / "systemd" / "install.sh")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.skipif(shutil.which("shellcheck") is None, reason="shellcheck absent")
def test_install_script_is_shellcheck_clean():
    r = subprocess.run(
        ["shellcheck", str(REPO / "systemd" / "install.sh")], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_install_script_probes_as_the_service_user_and_keeps_the_config_private():
    text = (REPO / "systemd" / "install.sh").read_text()
    assert 'runuser -u "$USER_NAME" --' in text  # check sees what the service will see
    assert "systemctl stop uwbnav.service" in text  # a running daemon holds the port and pins
    assert 'chmod 0640 "$CONF_DIR/config.toml"' in text
    for step in ("do_i2c 0", "do_spi 0", "do_serial_hw 0", "do_serial_cons 1", "--system-site-packages"):
        assert step in text, step
