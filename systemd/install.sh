#!/usr/bin/env bash
# Install uwbnav as a system service on Raspberry Pi OS Bookworm (docs/pi-setup.md).
#
#   sudo systemd/install.sh            # from a checkout of the repository, on the Pi
#
# Idempotent: run it again after `git pull` to update. Reboot once afterwards if it enabled
# I2C/SPI/UART (it says so).
set -euo pipefail

PREFIX=/opt/uwbnav
CONF_DIR=/etc/uwbnav
USER_NAME=uwbnav
SRC="$(cd "$(dirname "$0")/.." && pwd)"

if [ "$(id -u)" != "0" ]; then echo "run as root: sudo $0" >&2; exit 1; fi

echo "== packages"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# lgpio and spidev come from apt (they match the OS; the venv sees them through
# --system-site-packages, PEP 668); the other Python packages from apt are a fallback: the venv
# installs the versions pinned in constraints.txt (the ones the tests run on) over them.
# espeak-ng + alsa-utils speak; i2c-tools to debug.
apt-get install -y -qq --no-install-recommends \
  python3-venv python3-numpy python3-scipy python3-matplotlib python3-yaml python3-aiohttp \
  python3-gpiozero python3-lgpio python3-serial python3-smbus2 python3-spidev \
  espeak-ng alsa-utils i2c-tools rsync

echo "== interfaces (raspi-config: 0 = enable)"
REBOOT=0
if command -v raspi-config >/dev/null; then
  [ "$(raspi-config nonint get_i2c)" = "0" ] || { raspi-config nonint do_i2c 0; REBOOT=1; }
  [ "$(raspi-config nonint get_spi)" = "0" ] || { raspi-config nonint do_spi 0; REBOOT=1; }
  # UART on for the UWB bridge, no login console on it.
  [ "$(raspi-config nonint get_serial_hw)" = "0" ] || { raspi-config nonint do_serial_hw 0; REBOOT=1; }
  [ "$(raspi-config nonint get_serial_cons)" = "1" ] || { raspi-config nonint do_serial_cons 1; REBOOT=1; }
else
  echo "raspi-config not found: enable I2C, SPI and the UART by hand (docs/pi-setup.md)" >&2
fi
CFG_TXT=/boot/firmware/config.txt
if [ -f "$CFG_TXT" ]; then
  for line in "dtparam=i2c_arm_baudrate=10000" "dtparam=audio=on"; do
    # 10 kHz I2C: the BNO055 stretches the clock, which the Pi's I2C master mishandles.
    grep -qxF "$line" "$CFG_TXT" || { echo "$line" >> "$CFG_TXT"; REBOOT=1; }
  done
fi

echo "== user $USER_NAME"
for g in gpio i2c spi dialout audio; do getent group "$g" >/dev/null || groupadd --system "$g"; done
if ! id "$USER_NAME" >/dev/null 2>&1; then
  useradd --system --no-create-home --home-dir /var/lib/uwbnav --shell /usr/sbin/nologin \
    --user-group --groups gpio,i2c,spi,dialout,audio "$USER_NAME"
else
  usermod --append --groups gpio,i2c,spi,dialout,audio "$USER_NAME"
fi

echo "== code and venv in $PREFIX"
mkdir -p "$PREFIX"
rsync -a --delete --exclude .git --exclude .venv --exclude '__pycache__' "$SRC/" "$PREFIX/src/"
[ -x "$PREFIX/venv/bin/python" ] || python3 -m venv --system-site-packages "$PREFIX/venv"
"$PREFIX/venv/bin/python" -m pip install -q --upgrade pip
"$PREFIX/venv/bin/python" -m pip install -q -c "$PREFIX/src/constraints.txt" "$PREFIX/src"

echo "== config in $CONF_DIR"
mkdir -p "$CONF_DIR"
if [ ! -f "$CONF_DIR/config.toml" ]; then
  # The helmet example with its map path pointed at the installed copy of maps/.
  sed "s#^path = \"../maps/#path = \"$PREFIX/src/maps/#" "$SRC/examples/helmet.toml" > "$CONF_DIR/config.toml"
  echo "wrote $CONF_DIR/config.toml: edit anchors, ports and heading_offset_deg for your building"
else
  echo "keeping the existing $CONF_DIR/config.toml"
fi
# Readable by the service only: it may hold the status-page token.
chown root:"$USER_NAME" "$CONF_DIR/config.toml"
chmod 0640 "$CONF_DIR/config.toml"

echo "== service"
install -m 0644 "$SRC/systemd/uwbnav.service" /etc/systemd/system/uwbnav.service
systemctl daemon-reload
systemd-analyze verify /etc/systemd/system/uwbnav.service
# The directories the unit's StateDirectory=/LogsDirectory=/CacheDirectory= give the service, so
# that `check` below runs exactly as the service will: same user, same directories, same pins.
install -d -o "$USER_NAME" -g "$USER_NAME" -m 0750 /var/lib/uwbnav /var/log/uwbnav /var/cache/uwbnav
# A running daemon holds the serial port and the GPIO lines: stop it while check probes them.
systemctl stop uwbnav.service 2>/dev/null || true
runuser -u "$USER_NAME" -- env STATE_DIRECTORY=/var/lib/uwbnav LOGS_DIRECTORY=/var/log/uwbnav \
  CACHE_DIRECTORY=/var/cache/uwbnav GPIOZERO_PIN_FACTORY=lgpio LG_WD=/var/lib/uwbnav \
  "$PREFIX/venv/bin/python" -m uwbnav check --config "$CONF_DIR/config.toml" || \
  echo "uwbnav check reported problems (see above); the service will retry until they are fixed" >&2
systemctl enable uwbnav.service
if [ "$REBOOT" = "1" ]; then
  echo "== interfaces changed: reboot now (sudo reboot); the service starts at boot"
else
  systemctl restart uwbnav.service
  echo "== started: journalctl -u uwbnav -f"
fi
