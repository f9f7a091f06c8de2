"""BNO055 heading source over I2C (smbus2): NDOF fusion, persisted calibration, self-healing link.

What it does, in order (docs/devices.md):

1. Open ``/dev/i2c-<bus>`` and read CHIP_ID (0xA0), tolerating the NACKs of a chip still booting.
2. **Warm start** when the chip already runs the configured mode and axis map (the daemon was
   restarted, the chip was not): keep its live calibration. Otherwise **cold start**: CONFIG,
   reset, wait for boot, normal power, page 0, units, axis remap, restore the 22 saved offset
   bytes, then the fusion mode — every write read back.
3. Sample the 20-byte Euler + quaternion + linear-acceleration block at ``rate_hz`` and
   CALIB_STAT/SYS_STATUS/OPR_MODE at 2 Hz. A sample is dropped as a glitch (the Pi's
   clock-stretching corruption) when an angle is out of range, the quaternion is not unit
   length, or the heading jumps more than 90° and the next sample does not confirm it; an
   impossible acceleration only drops the acceleration.
4. Once fully calibrated for the mode, read the offsets (in CONFIG mode, ~50 ms without data)
   and save them to ``state_dir/bno055-calibration.json``, once per start.
5. On I2C errors (errno 121/5/110): retry the transaction; after 3 failed samples in a row
   ``health.state = "degraded"``; after :data:`LOST_AFTER_FAILURES` or a chip found back in CONFIG
   mode (a brown-out reset), ``"lost"``: close the bus, reopen with capped backoff and
   re-initialise. The first good sample sets ``"ok"`` again. Nothing here raises for a flaky
   link; :class:`~uwbnav.errors.DeviceError` is raised only when retrying is pointless (no I2C
   bus, permission denied, another chip at the address).

The yielded :class:`~uwbnav.records.Heading` carries the raw sensor heading (0..360°, clockwise)
and the gravity-removed linear acceleration (LIA_Data, m/s², the remapped sensor axes; the
positioner's stand/walk detector reads it); the daemon adds the config's ``heading_offset_deg``
to get a map bearing.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import json
import logging
import math
import os
import struct
import time
from collections.abc import AsyncIterator, Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Protocol

from uwbnav.drivers import bno055_registers as reg
from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.errors import CalibrationError, ConfigError, DeviceError, DeviceNotFound
from uwbnav.records import Heading

log = logging.getLogger(__name__)

CALIBRATION_FILE = "bno055-calibration.json"
#: errnos worth retrying: no ACK (chip busy/rebooting, stretch glitch), generic I/O, bus timeout
TRANSIENT_ERRNOS = frozenset({errno.EREMOTEIO, errno.EIO, errno.ETIMEDOUT, errno.EAGAIN})
#: one transaction is tried this often before the sample counts as failed (back-to-back block
#: transfers on a Pi NACK now and then; a second try a few ms later nearly always succeeds)
TRANSACTION_ATTEMPTS = 3
DEGRADED_AFTER_FAILURES = 3
#: ~1 s of failed samples at 20 Hz: long enough to ride out a burst, short enough that guidance
#: stops trusting the heading before the user walks far on a stale one
LOST_AFTER_FAILURES = 20
#: the status registers change slowly; reading them every sample would double bus time at 10 kHz
STATUS_PERIOD_S = 0.5
#: a head turns at most ~600°/s; an unconfirmed jump larger than this in one sample is a bit flip
MAX_UNCONFIRMED_JUMP_DEG = 90.0
#: no linear acceleration a head can feel is larger (m/s²): the default accelerometer range is
#: 4 g, so gravity-removed values stay within ~5 g; a bigger one is a corrupted byte
LIN_ACC_PLAUSIBLE_MPS2 = 50.0
BOOT_WAIT_S = 0.7  # datasheet: 400-650 ms after reset
MODE_SWITCH_S = 0.03  # datasheet: 7 ms from CONFIG, 19 ms to CONFIG; libraries use 20-30 ms
BOOT_POLL_S = 0.05
BOOT_TIMEOUT_S = 1.5


class SMBusLike(Protocol):
    """The part of ``smbus2.SMBus`` this driver uses."""

    def read_byte_data(self, i2c_addr: int, register: int) -> int: ...
    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int) -> list[int]: ...
    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None: ...
    def write_i2c_block_data(self, i2c_addr: int, register: int, data: list[int]) -> None: ...
    def close(self) -> None: ...


SMBusFactory = Callable[[int], SMBusLike]


class _Glitch(Exception):
    """A sample that was read but cannot be true."""


class _ChipReset(OSError):
    """The chip answers but is no longer in the configured mode: it reset behind our back."""


class _OffsetsRejected(OSError):
    """The saved calibration bytes were written but read back different: the chip refuses them."""


def _default_smbus_factory(bus: int) -> SMBusLike:
    from smbus2 import SMBus  # hardware library: imported only when a real bus is opened

    return SMBus(bus)


def open_bus(factory: SMBusFactory, bus: int) -> SMBusLike:
    """Open an I2C bus, turning the errors nobody can retry away into clear :class:`DeviceError`\\ s."""
    try:
        return factory(bus)
    except FileNotFoundError as exc:
        raise DeviceNotFound(
            f"I2C bus /dev/i2c-{bus} does not exist: enable I2C (raspi-config nonint do_i2c 0) or fix [imu] bus"
        ) from exc
    except PermissionError as exc:
        raise DeviceError(
            f"no permission to open /dev/i2c-{bus}: add the service user to group 'i2c'"
        ) from exc


class Bno055:
    """Blocking register access to one chip, with per-transaction retries. Not thread-safe: one owner."""

    def __init__(
        self,
        smbus: SMBusLike,
        address: int,
        *,
        sleep: Callable[[float], None] = time.sleep,
        on_retry: Callable[[OSError], None] | None = None,
    ) -> None:
        self.smbus = smbus
        self.address = address
        self.sleep = sleep
        self.on_retry = on_retry

    def _xfer(self, fn: Callable[[], Any]) -> Any:
        for attempt in range(TRANSACTION_ATTEMPTS):
            try:
                return fn()
            except OSError as exc:
                if exc.errno not in TRANSIENT_ERRNOS or attempt == TRANSACTION_ATTEMPTS - 1:
                    raise
                if self.on_retry:
                    self.on_retry(exc)
                self.sleep(0.002 * (attempt + 1))
        raise AssertionError("unreachable")

    def read(self, register: int, length: int = 1) -> bytes:
        if length == 1:
            return bytes([self._xfer(lambda: self.smbus.read_byte_data(self.address, register))])
        return bytes(self._xfer(lambda: self.smbus.read_i2c_block_data(self.address, register, length)))

    def write(self, register: int, value: int) -> None:
        self._xfer(lambda: self.smbus.write_byte_data(self.address, register, value & 0xFF))

    def write_checked(self, register: int, value: int, *, mask: int = 0xFF, what: str = "") -> None:
        """Write then read back; a value that does not stick is an I/O error (retried by the caller)."""
        self.write(register, value)
        got = self.read(register)[0]
        if got & mask != value & mask:
            raise OSError(errno.EIO, f"BNO055 {what or hex(register)} wrote 0x{value:02x}, reads 0x{got:02x}")

    # -- chip-level operations ------------------------------------------------------------------
    def chip_id(self) -> int:
        return self.read(reg.CHIP_ID)[0]

    def wait_for_boot(self, timeout_s: float = BOOT_TIMEOUT_S) -> int:
        """Poll CHIP_ID through the boot NACKs; returns the id read. Raises the last OSError on timeout."""
        last: OSError | None = None
        for _ in range(max(1, int(timeout_s / BOOT_POLL_S))):
            try:
                return self.chip_id()
            except OSError as exc:
                if exc.errno not in TRANSIENT_ERRNOS:
                    raise
                last = exc
                self.sleep(BOOT_POLL_S)
        assert last is not None
        raise last

    def mode(self) -> int:
        return self.read(reg.OPR_MODE)[0] & 0x0F

    def set_mode(self, mode: int) -> None:
        self.write_checked(reg.OPR_MODE, mode, mask=0x0F, what="OPR_MODE")
        self.sleep(MODE_SWITCH_S)

    def units_and_power(self) -> tuple[int, int]:
        """(UNIT_SEL, PWR_MODE) as the chip holds them now."""
        return self.read(reg.UNIT_SEL)[0], self.read(reg.PWR_MODE)[0] & 0x03

    def axis_map(self) -> tuple[int, int]:
        config, sign = self.read(reg.AXIS_MAP_CONFIG, 2)
        return config & 0x3F, sign & 0x07

    def reset(self) -> None:
        """RST_SYS, then wait for the chip to answer again (the trigger write itself may NACK)."""
        with contextlib.suppress(OSError):
            self.smbus.write_byte_data(self.address, reg.SYS_TRIGGER, reg.SYS_TRIGGER_RST_SYS)
        self.sleep(BOOT_WAIT_S)
        self.wait_for_boot()

    def configure(self, mode: int, axis_map: tuple[int, int], offsets: bytes | None) -> None:
        """Cold start: reset and program every config register, restoring ``offsets`` if given."""
        self.set_mode(reg.MODES["config"])
        self.reset()
        self.set_mode(reg.MODES["config"])  # the reset leaves CONFIG, but say so explicitly
        self.write_checked(reg.PWR_MODE, reg.PWR_MODE_NORMAL, what="PWR_MODE")
        self.write(reg.PAGE_ID, 0)
        self.write_checked(reg.UNIT_SEL, reg.UNIT_SEL_DEFAULT, what="UNIT_SEL")
        self.write_checked(reg.AXIS_MAP_CONFIG, axis_map[0], mask=0x3F, what="AXIS_MAP_CONFIG")
        self.write_checked(reg.AXIS_MAP_SIGN, axis_map[1], mask=0x07, what="AXIS_MAP_SIGN")
        if offsets is not None:
            self.write_offsets(offsets)
        self.set_mode(mode)

    def write_offsets(self, offsets: bytes) -> None:
        """Write the 22 bytes in register order (a pair applies on its MSB) and verify. CONFIG mode only."""
        if len(offsets) != reg.OFFSETS_LEN:
            raise ValueError(f"BNO055 calibration profile needs {reg.OFFSETS_LEN} bytes, got {len(offsets)}")
        data = list(offsets)
        self._xfer(lambda: self.smbus.write_i2c_block_data(self.address, reg.OFFSETS_START, data))
        back = self.read(reg.OFFSETS_START, reg.OFFSETS_LEN)
        if back != bytes(offsets):
            raise _OffsetsRejected(errno.EIO, "BNO055 calibration offsets did not read back as written")

    def read_offsets(self, resume_mode: int) -> bytes:
        """The 22 calibration bytes; switches to CONFIG for the read and back to ``resume_mode``."""
        self.set_mode(reg.MODES["config"])
        try:
            return self.read(reg.OFFSETS_START, reg.OFFSETS_LEN)
        finally:
            self.set_mode(resume_mode)

    def status(self) -> dict[str, int]:
        """CALIB_STAT .. OPR_MODE in one read."""
        b = self.read(reg.CALIB_STAT, reg.STATUS_BLOCK_LEN)
        return {
            "calib_stat": b[0],
            "st_result": b[reg.ST_RESULT - reg.CALIB_STAT],
            "sys_status": b[reg.SYS_STATUS - reg.CALIB_STAT],
            "sys_err": b[reg.SYS_ERR - reg.CALIB_STAT],
            "mode": b[reg.OPR_MODE - reg.CALIB_STAT] & 0x0F,
        }

    def fusion(self) -> tuple[float, float, float, tuple[float, float, float, float]]:
        """(heading, roll, pitch, quaternion), validated; raises :class:`_Glitch` for impossible values."""
        return self._checked(*reg.decode_fusion_block(self.read(reg.EUL_HEADING, reg.FUSION_BLOCK_LEN)))

    def sample(
        self,
    ) -> tuple[float, float, float, tuple[float, float, float, float], tuple[float, float, float] | None]:
        """:meth:`fusion` plus the linear acceleration (m/s²), in one 20-byte read from 0x1A.

        The acceleration is ``None`` when a component is beyond what the chip can report
        (:data:`LIN_ACC_PLAUSIBLE_MPS2`: a flipped sign bit reads ±300 m/s²); the heading is
        still good then, its own checks decide that.
        """
        block = self.read(reg.EUL_HEADING, reg.SAMPLE_BLOCK_LEN)
        fused = self._checked(*reg.decode_fusion_block(block[: reg.FUSION_BLOCK_LEN]))
        acc: tuple[float, float, float] | None = reg.decode_lin_acc(block[reg.LIA_X - reg.EUL_HEADING :])
        if acc is not None and max(abs(c) for c in acc) > LIN_ACC_PLAUSIBLE_MPS2:
            acc = None
        return (*fused, acc)

    @staticmethod
    def _checked(
        heading: float, roll: float, pitch: float, q: tuple[float, float, float, float]
    ) -> tuple[float, float, float, tuple[float, float, float, float]]:
        norm = math.sqrt(sum(c * c for c in q))
        if not 0.0 <= heading <= 360.0 or not -180.0 <= roll <= 180.0 or not -90.0 <= pitch <= 90.0:
            raise _Glitch(f"angle out of range (heading {heading:.1f}, roll {roll:.1f}, pitch {pitch:.1f})")
        if abs(norm - 1.0) > 0.05:
            raise _Glitch(f"quaternion norm {norm:.3f}")
        return heading % 360.0, roll, pitch, q


# -- calibration file ---------------------------------------------------------------------------
def _offsets_implausible(offsets: bytes) -> str:
    """Why 22 offset bytes cannot come from a calibrated BNO055 ("" if they can).

    Datasheet §3.6.4 limits: magnetometer offsets ±6400 LSB, accelerometer radius ±1000,
    magnetometer radius ±960. A file that breaks them was corrupted or written by something else.
    """
    v = struct.unpack("<11h", offsets)
    if any(abs(m) > 6400 for m in v[3:6]):
        return f"magnetometer offsets {list(v[3:6])} exceed ±6400"
    if abs(v[9]) > 1000 or abs(v[10]) > 960:
        return f"radii accel {v[9]} / mag {v[10]} exceed ±1000 / ±960"
    return ""


def load_calibration(path: Path, *, bus: int | None = None, address: int | None = None) -> bytes | None:
    """The saved 22 offset bytes, ``None`` if there is no file.

    :class:`CalibrationError` if the file is malformed, holds values no BNO055 reports, names
    another chip, or was saved for a chip at another ``bus``/``address`` than the one given
    (keys ``chip``, ``bus``, ``address`` are checked when present, so older files still load).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read BNO055 calibration: {exc.strerror}") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CalibrationError(f"{path}: not JSON (line {exc.lineno}): {exc.msg}") from exc
    offsets = doc.get("offsets") if isinstance(doc, dict) else None
    if (
        not isinstance(offsets, list)
        or len(offsets) != reg.OFFSETS_LEN
        or not all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 255 for v in offsets)
    ):
        raise CalibrationError(f"{path}: key 'offsets' must be a list of {reg.OFFSETS_LEN} bytes (0..255)")
    chip = doc.get("chip", "bno055")
    if chip != "bno055":
        raise CalibrationError(f"{path}: saved for chip {chip!r}, not a bno055")
    for key, want in (("bus", bus), ("address", address)):
        got = doc.get(key)
        if want is not None and got is not None and got != want:
            shown = (lambda v: f"0x{v:02x}" if isinstance(v, int) else repr(v)) if key == "address" else repr
            raise CalibrationError(
                f"{path}: saved for the BNO055 at {key} {shown(got)}, this one is at {shown(want)}; "
                "delete the file to recalibrate"
            )
    why = _offsets_implausible(bytes(offsets))
    if why:
        raise CalibrationError(f"{path}: key 'offsets' is not a BNO055 calibration profile: {why}")
    return bytes(offsets)


def save_calibration(
    path: Path,
    offsets: bytes,
    *,
    calib: tuple[int, int, int, int],
    mode: str,
    bus: int | None = None,
    address: int | None = None,
) -> None:
    """Write the offsets atomically (a crash mid-write leaves the old file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc: dict[str, Any] = {
        "chip": "bno055",
        "bus": bus,
        "address": address,
        "offsets": list(offsets),
        "calib": list(calib),
        "mode": mode,
        "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


# -- the source ---------------------------------------------------------------------------------
class Bno055Source(RecordSource):
    """Async source of :class:`~uwbnav.records.Heading` from a BNO055 on I2C.

    :param bus: I2C bus number (``/dev/i2c-<bus>``; 3 for a bit-banged ``i2c-gpio`` bus).
    :param address: 7-bit address, 0x28 on most breakouts (0x29 with ADR high).
    :param state_dir: where ``bno055-calibration.json`` lives; ``None`` disables persistence.
    :param calibration_file: another path for the calibration file (overrides ``state_dir``).
    :param axis_remap: placement preset "P0".."P7" or a raw ``(AXIS_MAP_CONFIG, AXIS_MAP_SIGN)`` pair.
    :param mode: fusion mode: "ndof" (absolute, magnetometer), "imu" (relative, no magnetometer),
        "compass", "m4g", "ndof_fmc_off".
    :param rate_hz: heading samples per second (the chip fuses at 100 Hz).
    :param smbus_factory: ``bus -> SMBus``-like; default ``smbus2.SMBus``; tests pass
        :meth:`uwbnav.drivers.fake_smbus.FakeSMBus.factory`.
    :param sleep: blocking sleep used inside the I2C thread (boot and mode-switch waits).
    :param backoff_s: (first, cap) seconds between reconnection attempts while lost.
    """

    backend = "bno055"

    def __init__(
        self,
        bus: int = 1,
        address: int = 0x28,
        *,
        state_dir: Path | None,
        calibration_file: Path | None = None,
        axis_remap: str | tuple[int, int] = "P1",
        mode: str = "ndof",
        rate_hz: float = 20.0,
        smbus_factory: SMBusFactory | None = None,
        clock: Clock = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        backoff_s: tuple[float, float] = (0.5, 5.0),
    ) -> None:
        super().__init__(clock=clock)
        if not 0 < rate_hz <= 100:
            raise ConfigError(f"BNO055 rate_hz must be in (0, 100], got {rate_hz!r}")
        if not 0x08 <= address <= 0x77:
            raise ConfigError(f"BNO055 address 0x{address:x} is not a 7-bit I2C address")
        self.bus_number = bus
        self.address = address
        self.mode_name = mode.strip().lower()
        self.mode = reg.resolve_mode(mode)
        self.axis_map = reg.resolve_axis_remap(axis_remap)
        self.period_s = 1.0 / rate_hz
        if calibration_file is not None:
            self.calibration_path: Path | None = Path(calibration_file)
        else:
            self.calibration_path = Path(state_dir) / CALIBRATION_FILE if state_dir is not None else None
        self.smbus_factory = smbus_factory or _default_smbus_factory
        self.sleep = sleep
        self.backoff_s = backoff_s
        self.calib: tuple[int, int, int, int] | None = None
        self.last_status: dict[str, int] = {}
        self.saved_this_run = False
        #: set when the chip refused the saved offsets: later cold starts do without them
        self._offsets_rejected = False
        self._smbus: SMBusLike | None = None
        self._chip: Bno055 | None = None
        self._closed = False
        self._failures = 0
        self._last_heading: float | None = None
        self._pending_jump: float | None = None
        self._next_status_t = -math.inf
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="uwbnav-bno055")

    # -- blocking side (runs in the I2C thread) ---------------------------------------------------
    def _restore_offsets(self) -> bytes | None:
        if self.calibration_path is None or self._offsets_rejected:
            return None
        try:
            return load_calibration(self.calibration_path, bus=self.bus_number, address=self.address)
        except CalibrationError as exc:
            log.warning("ignoring saved calibration: %s", exc)
            self.health.count("calibration_file_bad")
            return None

    def _connect(self) -> str:
        """Open, identify and configure; returns "warm" or "cold". Blocking.

        On any failure the bus is closed again, so the caller never samples a half-configured chip.
        """
        try:
            return self._connect_once()
        except BaseException:
            self._disconnect()
            raise

    def _connect_once(self) -> str:
        self._disconnect()
        self._smbus = open_bus(self.smbus_factory, self.bus_number)
        chip = Bno055(
            self._smbus, self.address, sleep=self.sleep, on_retry=lambda e: self.health.count("retries")
        )
        self._chip = chip
        chip_id = chip.wait_for_boot()
        if chip_id != reg.CHIP_ID_VALUE:
            raise DeviceNotFound(
                f"device at 0x{self.address:02x} on /dev/i2c-{self.bus_number} has chip id 0x{chip_id:02x}, "
                f"not a BNO055 (0xa0): check [imu] address"
            )
        if chip.mode() == self.mode and chip.axis_map() == self.axis_map and self._units_ok(chip):
            return "warm"
        offsets = self._restore_offsets()
        try:
            chip.configure(self.mode, self.axis_map, offsets)
        except _OffsetsRejected:
            # a profile the chip will not hold would fail every cold start: run uncalibrated instead
            log.warning(
                "BNO055 refused the saved calibration from %s; starting without it (it will be "
                "saved again once the chip is fully calibrated)",
                self.calibration_path,
            )
            self.health.count("calibration_rejected")
            self._offsets_rejected = True
            offsets = None
            chip.configure(self.mode, self.axis_map, None)
        if offsets is not None:
            self.health.count("calibration_restored")
        return "cold"

    @staticmethod
    def _units_ok(chip: Bno055) -> bool:
        """Degrees and normal power, as a cold start sets them (bit 7 only flips the pitch sign)."""
        unit_sel, pwr_mode = chip.units_and_power()
        return unit_sel & 0x17 == reg.UNIT_SEL_DEFAULT & 0x17 and pwr_mode == reg.PWR_MODE_NORMAL

    def _disconnect(self) -> None:
        if self._smbus is not None:
            with contextlib.suppress(OSError):
                self._smbus.close()
        self._smbus = None
        self._chip = None

    def _sample(
        self, now: float
    ) -> tuple[float, tuple[int, int, int, int] | None, tuple[float, float, float] | None]:
        """One heading with its linear acceleration (and, when due, the status). Blocking.
        Raises OSError / _Glitch."""
        chip = self._chip
        assert chip is not None
        if now >= self._next_status_t:
            st = chip.status()
            self.last_status = st
            self._next_status_t = now + STATUS_PERIOD_S
            if st["mode"] != self.mode:
                # a brown-out or watchdog reset puts the chip back in CONFIG with defaults
                raise _ChipReset(
                    errno.EIO, f"BNO055 left {self.mode_name} mode (reads 0x{st['mode']:x}): chip reset?"
                )
            self.calib = reg.decode_calib(st["calib_stat"])
            if (
                not self.saved_this_run
                and self.calibration_path is not None
                and reg.is_fully_calibrated(self.mode_name, self.calib)
            ):
                self._save(chip)
        heading, _roll, _pitch, _q, acc = chip.sample()
        if acc is None:
            self.health.count("lin_acc_glitches")
        return heading, self.calib, acc

    def _save(self, chip: Bno055) -> None:
        assert self.calibration_path is not None and self.calib is not None
        offsets = chip.read_offsets(self.mode)
        try:
            save_calibration(
                self.calibration_path,
                offsets,
                calib=self.calib,
                mode=self.mode_name,
                bus=self.bus_number,
                address=self.address,
            )
        except OSError as exc:
            log.warning("cannot save BNO055 calibration to %s: %s", self.calibration_path, exc)
            self.health.count("calibration_save_failed")
        else:
            log.info("BNO055 fully calibrated; offsets saved to %s", self.calibration_path)
            self.health.count("calibration_saved")
            self._offsets_rejected = False  # the chip just produced these: a re-init may use them
        self.saved_this_run = True  # once per start, even if the disk refused: no retry storm

    # -- async side -----------------------------------------------------------------------------
    async def _run(self, fn: Callable[..., Any], *args: Any) -> Any:
        return await asyncio.get_running_loop().run_in_executor(self._executor, fn, *args)

    async def _drop_link(self) -> None:
        """Close the bus so the next round reopens it and re-initialises the chip."""
        if not self._closed:  # after close() the executor is gone and close() released the bus
            await self._run(self._disconnect)

    def _plausible_jump(self, heading: float) -> bool:
        """False for a single unconfirmed jump > 90° (a flipped high bit); two in a row are real."""
        last = self._last_heading
        if last is None:
            return True
        jump = abs((heading - last + 180.0) % 360.0 - 180.0)
        if jump <= MAX_UNCONFIRMED_JUMP_DEG:
            self._pending_jump = None
            return True
        if (
            self._pending_jump is not None
            and abs((heading - self._pending_jump + 180.0) % 360.0 - 180.0) < 20.0
        ):
            self._pending_jump = None
            return True
        self._pending_jump = heading
        return False

    def _fail(self, why: str) -> None:
        self._failures += 1
        self.health.count("failed_samples")
        if self._failures >= LOST_AFTER_FAILURES:
            self._set_state("lost", why)
        elif self._failures >= DEGRADED_AFTER_FAILURES:
            self._set_state("degraded", why)

    def _set_state(self, state: str, detail: str) -> None:
        if self.health.state != state:
            (log.info if state == "ok" else log.warning)("BNO055 %s: %s", state, detail)
        self.health.state = state
        self.health.detail = detail

    async def records(self) -> AsyncIterator[Heading]:
        backoff = self.backoff_s[0]
        while not self._closed:
            if self._chip is None:
                try:
                    how = await self._run(self._connect)
                except DeviceError:
                    self.health.state = "error"
                    raise
                except OSError as exc:
                    self.health.count("reconnects")
                    self._set_state(
                        "lost",
                        f"cannot start the BNO055 at 0x{self.address:02x} on /dev/i2c-{self.bus_number} "
                        f"({exc}); check wiring and `i2cdetect -y {self.bus_number}`; "
                        f"retrying in {backoff:.1f} s",
                    )
                    await asyncio.sleep(backoff)
                    backoff = min(backoff * 2, self.backoff_s[1])
                    continue
                backoff = self.backoff_s[0]
                self._failures = 0
                self._last_heading = None
                self._next_status_t = -math.inf
                self.health.count(f"{how}_starts")
                self.health.detail = f"{self.mode_name} mode, {how} start"
            t0 = self.clock()
            try:
                heading, calib, acc = await self._run(self._sample, t0)
            except _Glitch as exc:
                self.health.count("glitches")
                self._fail(f"implausible sample: {exc}")
                if self.health.state == "lost":
                    await self._drop_link()  # a second of garbage: start the chip afresh
            except _ChipReset as exc:
                self.health.count("chip_resets")
                self._failures = max(self._failures, DEGRADED_AFTER_FAILURES - 1)
                self._fail(f"{exc.strerror}; re-initialising")
                await self._drop_link()
            except OSError as exc:
                self._fail(f"I2C error: {exc}")
                if self.health.state == "lost" or exc.errno not in TRANSIENT_ERRNOS:
                    await self._drop_link()
            else:
                if self._closed:
                    break
                if self._plausible_jump(heading):
                    self._last_heading = heading
                    self._failures = 0
                    if self.health.state != "ok":
                        if self.health.state != "starting":
                            self.health.count("recoveries")
                            self.health.detail = f"{self.mode_name} mode, recovered"
                        self._set_state("ok", self.health.detail)
                    yield Heading(t=self.clock(), yaw_deg=heading, calib=calib, lin_acc_mps2=acc)
                else:
                    self.health.count("glitches")
                    self._fail("heading jump not confirmed by the next sample")
            await asyncio.sleep(max(0.0, self.period_s - (self.clock() - t0)))

    async def close(self) -> None:
        """Stop sampling and release the bus (the chip keeps running and keeps its calibration)."""
        self._closed = True
        with contextlib.suppress(RuntimeError):
            await self._run(self._disconnect)
        self._executor.shutdown(wait=False)
        await super().close()


# -- probe for `uwbnav check` -------------------------------------------------------------------
def probe_bno055(
    bus: int = 1,
    address: int = 0x28,
    smbus_factory: SMBusFactory | None = None,
    *,
    sleep: Callable[[float], None] = time.sleep,
) -> dict[str, Any]:
    """Identify the chip and report self-test, status, calibration and one heading; never raises.

    A chip found in CONFIG mode (nothing drives it) is switched to NDOF so a heading can be
    shown; a chip already in a fusion mode is left as it is. ``"ok"`` is True when the chip id is
    right, the power-on self-test passed and the system reports no error.
    """
    out: dict[str, Any] = {"device": "bno055", "bus": bus, "address": f"0x{address:02x}", "ok": False}
    factory = smbus_factory or _default_smbus_factory
    smbus: SMBusLike | None = None
    try:
        smbus = open_bus(factory, bus)
        chip = Bno055(smbus, address, sleep=sleep)
        chip_id = chip.wait_for_boot()
        out["chip_id"] = f"0x{chip_id:02x}"
        if chip_id != reg.CHIP_ID_VALUE:
            out["error"] = f"chip id 0x{chip_id:02x} is not a BNO055 (0xa0)"
            return out
        lsb, msb = chip.read(reg.SW_REV_LSB, 2)
        out["sw_rev"] = f"0x{msb:02x}{lsb:02x}"
        st = chip.status()
        if st["mode"] == reg.MODES["config"]:
            chip.set_mode(reg.MODES["ndof"])
            sleep(0.1)  # first fused sample
            out["note"] = "chip was in CONFIG mode; switched to NDOF for the probe"
            st = chip.status()
        tests = reg.self_test_bits(st["st_result"])
        out["self_test"] = {**tests, "passed": all(tests.values())}
        out["mode"] = reg.MODE_NAMES.get(st["mode"], f"0x{st['mode']:x}")
        out["sys_status"] = st["sys_status"]
        out["sys_error"] = st["sys_err"]
        out["calib"] = dict(
            zip(("sys", "gyro", "accel", "mag"), reg.decode_calib(st["calib_stat"]), strict=True)
        )
        out["axis_map"] = [f"0x{v:02x}" for v in chip.axis_map()]
        try:
            heading, roll, pitch, _q = chip.fusion()
            out.update(heading_deg=round(heading, 2), roll_deg=round(roll, 2), pitch_deg=round(pitch, 2))
        except _Glitch as exc:
            out["heading_deg"] = None
            out["heading_error"] = str(exc)
        out["ok"] = out["self_test"]["passed"] and st["sys_status"] != reg.SYS_STATUS_ERROR
        if not out["ok"]:
            out["error"] = f"self-test {tests} / system status {st['sys_status']} error {st['sys_err']}"
    except DeviceError as exc:
        out["error"] = str(exc)
    except OSError as exc:
        out["error"] = (
            f"no answer at 0x{address:02x} on /dev/i2c-{bus}: {exc} (check wiring, `i2cdetect -y {bus}`)"
        )
    finally:
        if smbus is not None:
            with contextlib.suppress(OSError):
                smbus.close()
    return out
