"""A fake I2C bus with a register-level model of the BNO055, for tests, ``check`` and the simulator.

:class:`FakeSMBus` has the smbus2 ``SMBus`` methods the driver uses (``read_byte_data``,
``write_byte_data``, ``read_i2c_block_data``, ``write_i2c_block_data``, ``close``) and routes
them by address to chip models; an address with no chip raises ``OSError(121)`` like a real
missing ACK. :class:`FakeBno055` models what the driver relies on:

* CHIP_ID 0xA0 and the die ids; block reads auto-increment through the register file.
* OPR_MODE writes read back (low nibble); PWR_MODE, UNIT_SEL, SYS_TRIGGER's crystal bit, the axis
  remap and the 22 calibration-offset bytes are writable **only in CONFIG mode** (writes in
  other modes are silently ignored, as on the chip); an axis map with two axes on one source is
  rejected and the old value kept; read-only registers ignore writes.
* Fusion data (Euler heading/roll/pitch and a consistent quaternion) from the settable
  :attr:`yaw_deg`, :attr:`roll_deg`, :attr:`pitch_deg`, and the linear acceleration (LIA_Data,
  0x28..0x2D) from the settable :attr:`lin_acc_mps2`; all zeros in CONFIG mode.
* CALIB_STAT from the settable :attr:`calib` (reads 0 in CONFIG mode); ST_RESULT 0x0F;
  SYS_STATUS 5 (fusion running) in a fusion mode, 0 (idle) in CONFIG.
* SYS_TRIGGER RST_SYS resets every register (offsets and calibration are lost) and NACKs the
  next :attr:`boot_nacks` transactions while "booting"; :meth:`brownout` does the same unasked.
* Faults to inject: :meth:`fail_next` (``OSError`` with any errno, default 121),
  :attr:`reject_offsets` (offset writes do not stick),
  :meth:`glitch_next` (flips bit 7 of one byte of the next block reads, the Pi's clock-stretch
  symptom), :meth:`disconnect` / :meth:`reconnect`, a seeded random :attr:`fail_rate`.

It does **not** model timing (boot and mode-switch delays are counted in transactions, not
seconds), page 1, the raw sensor registers, axis remap applied to the data, or how a real chip
calibrates itself (tests set :attr:`calib` directly). Every transaction is kept in
:attr:`log` as ``(op, address, register, payload)`` so a test can check what the driver did.
"""

from __future__ import annotations

import errno
import random
import struct
from collections.abc import Callable, Iterable

from uwbnav.drivers import bno055_registers as reg

#: registers the chip lets you write only in CONFIG mode (the rest of 0x3B..0x6A is config too)
_CONFIG_ONLY = {reg.UNIT_SEL, reg.PWR_MODE, reg.TEMP_SOURCE, reg.AXIS_MAP_CONFIG, reg.AXIS_MAP_SIGN} | set(
    range(reg.OFFSETS_START, reg.OFFSETS_START + reg.OFFSETS_LEN)
)
_WRITABLE_ANY_MODE = {reg.OPR_MODE, reg.SYS_TRIGGER, reg.PAGE_ID}


def _nack(code: int = errno.EREMOTEIO) -> OSError:
    return OSError(code, f"[Errno {code}] {'Remote I/O error' if code == errno.EREMOTEIO else 'I/O error'}")


class FakeBno055:
    """Register model of one BNO055 (see the module docstring for what is and is not modelled)."""

    def __init__(self, *, yaw_deg: float = 0.0, calib: tuple[int, int, int, int] = (0, 0, 0, 0)) -> None:
        self.yaw_deg = yaw_deg
        self.roll_deg = 0.0
        self.pitch_deg = 0.0
        #: gravity-removed acceleration the chip reports (m/s², sensor axes)
        self.lin_acc_mps2: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.calib = calib
        #: the 22 offset bytes the chip reports once calibrated by motion (tests may set them):
        #: accel (-12, 25, -8), mag (-150, 320, 45), gyro (-1, 2, 0), radii 1000 / 720
        self.learned_offsets: bytes = struct.pack("<11h", -12, 25, -8, -150, 320, 45, -1, 2, 0, 1000, 720)
        self.boot_nacks = 3
        self.fail_rate = 0.0
        #: the chip does not hold written offsets (they read back as before): a fault to inject
        self.reject_offsets = False
        self.resets = 0
        self._rng = random.Random(0)
        self._fail_queue: list[int] = []
        self._glitches = 0
        self._disconnected = False
        self._booting = 0
        self._power_on()

    # -- state -------------------------------------------------------------------------------
    def _power_on(self) -> None:
        self.regs = bytearray(0x80)
        self.regs[reg.CHIP_ID] = reg.CHIP_ID_VALUE
        self.regs[reg.ACC_ID] = reg.ACC_ID_VALUE
        self.regs[reg.MAG_ID] = reg.MAG_ID_VALUE
        self.regs[reg.GYR_ID] = reg.GYR_ID_VALUE
        self.regs[reg.SW_REV_LSB] = 0x11
        self.regs[reg.SW_REV_MSB] = 0x03
        self.regs[reg.BL_REV] = 0x15
        self.regs[reg.ST_RESULT] = 0x0F
        self.regs[reg.UNIT_SEL] = 0x80
        self.regs[reg.AXIS_MAP_CONFIG] = 0x24
        self.regs[reg.AXIS_MAP_SIGN] = 0x00
        self.offsets_restored = False

    @property
    def mode(self) -> int:
        """Current OPR_MODE (low nibble)."""
        return self.regs[reg.OPR_MODE] & 0x0F

    @property
    def mode_name(self) -> str:
        return reg.MODE_NAMES.get(self.mode, f"0x{self.mode:02x}")

    @property
    def offsets(self) -> bytes:
        """The 22 offset/radius bytes as the registers hold them now."""
        return bytes(self.regs[reg.OFFSETS_START : reg.OFFSETS_START + reg.OFFSETS_LEN])

    def _calibrated_profile(self) -> bytes:
        return self.offsets if self.offsets_restored else self.learned_offsets

    # -- fault injection ---------------------------------------------------------------------
    def fail_next(self, n: int = 1, code: int = errno.EREMOTEIO) -> None:
        """Make the next ``n`` transactions raise ``OSError(code)``."""
        self._fail_queue.extend([code] * n)

    def glitch_next(self, n: int = 1) -> None:
        """Flip bit 7 of one byte in each of the next ``n`` block reads (clock-stretch corruption)."""
        self._glitches += n

    def disconnect(self) -> None:
        """Every transaction NACKs until :meth:`reconnect` (a loose wire)."""
        self._disconnected = True

    def reconnect(self) -> None:
        self._disconnected = False

    def brownout(self) -> None:
        """The chip resets by itself: CONFIG mode, default registers, calibration lost."""
        self.resets += 1
        self._power_on()
        self._booting = self.boot_nacks

    def seed(self, seed: int) -> None:
        self._rng = random.Random(seed)

    def _check_fault(self) -> None:
        if self._disconnected:
            raise _nack()
        if self._booting > 0:
            self._booting -= 1
            raise _nack()
        if self._fail_queue:
            raise _nack(self._fail_queue.pop(0))
        if self.fail_rate and self._rng.random() < self.fail_rate:
            raise _nack()

    # -- register access ---------------------------------------------------------------------
    def _live(self, r: int) -> int:
        """Value of one register, computing the data registers from the simulated pose."""
        fusion = self.mode in (reg.MODES[m] for m in reg.FUSION_MODES)
        if reg.EUL_HEADING <= r < reg.EUL_HEADING + reg.FUSION_BLOCK_LEN:
            if not fusion:
                return 0
            block = reg.encode_fusion_block(self.yaw_deg, self.roll_deg, self.pitch_deg)
            return block[r - reg.EUL_HEADING]
        if reg.LIA_X <= r < reg.LIA_X + reg.LIA_LEN:
            return reg.encode_lin_acc(self.lin_acc_mps2)[r - reg.LIA_X] if fusion else 0
        if r == reg.CALIB_STAT:
            return reg.encode_calib(self.calib) if self.mode != reg.MODES["config"] else 0
        if r == reg.SYS_STATUS:
            return reg.SYS_STATUS_FUSION_RUNNING if fusion else 0
        if r == reg.TEMP:
            return 24
        if reg.OFFSETS_START <= r < reg.OFFSETS_START + reg.OFFSETS_LEN and reg.is_fully_calibrated(
            "ndof", self.calib
        ):
            return self._calibrated_profile()[r - reg.OFFSETS_START]
        return self.regs[r]

    def read(self, register: int, length: int) -> list[int]:
        self._check_fault()
        data = [self._live((register + i) & 0x7F) for i in range(length)]
        if self._glitches and length > 1:
            self._glitches -= 1
            i = self._rng.randrange(length)
            data[i] ^= 0x80
        return data

    def write(self, register: int, values: Iterable[int]) -> None:
        self._check_fault()
        for i, value in enumerate(values):
            self._write_one((register + i) & 0x7F, int(value) & 0xFF)

    def _write_one(self, r: int, value: int) -> None:
        in_config = self.mode == reg.MODES["config"]
        if r == reg.SYS_TRIGGER:
            if value & reg.SYS_TRIGGER_RST_SYS:
                self.resets += 1
                self._power_on()
                self._booting = self.boot_nacks
                return
            if in_config:
                self.regs[r] = value & 0xC0  # crystal / interrupt-reset bits; self-test passes at once
            return
        if r == reg.OPR_MODE:
            self.regs[r] = value & 0x0F
            return
        if r in _WRITABLE_ANY_MODE:
            self.regs[r] = value
            return
        if r in _CONFIG_ONLY:
            if not in_config:
                return
            if r == reg.AXIS_MAP_CONFIG and not reg.axis_map_valid(value):
                return
            if self.reject_offsets and reg.OFFSETS_START <= r < reg.OFFSETS_START + reg.OFFSETS_LEN:
                return
            self.regs[r] = value
            if r == reg.OFFSETS_START + reg.OFFSETS_LEN - 1:
                self.offsets_restored = True  # a pair applies on its MSB; the last byte completes the set
            return
        # read-only or unmodelled register: ignored, like writes to the chip's data registers


class FakeSMBus:
    """smbus2-compatible fake bus; chips by 7-bit address. Use :meth:`factory` as ``smbus_factory``."""

    def __init__(self, bus: int = 1, chips: dict[int, FakeBno055] | None = None) -> None:
        self.bus = bus
        self.chips: dict[int, FakeBno055] = chips if chips is not None else {0x28: FakeBno055()}
        self.log: list[tuple[str, int, int, object]] = []
        self.opens = 0
        self.closed = False

    @classmethod
    def with_bno055(cls, address: int = 0x28, **chip_kwargs: object) -> tuple[FakeSMBus, FakeBno055]:
        """A bus holding one fake BNO055; returns both."""
        chip = FakeBno055(**chip_kwargs)  # type: ignore[arg-type]
        return cls(chips={address: chip}), chip

    def factory(self) -> Callable[[int], FakeSMBus]:
        """A ``smbus_factory`` that "reopens" this same bus, so chip state survives a reconnect."""

        def open_bus(bus: int) -> FakeSMBus:
            if bus != self.bus:
                raise FileNotFoundError(errno.ENOENT, f"No such file or directory: '/dev/i2c-{bus}'")
            self.opens += 1
            self.closed = False
            return self

        return open_bus

    def _chip(self, address: int) -> FakeBno055:
        if self.closed:
            raise OSError(errno.EBADF, "bus is closed")
        chip = self.chips.get(address)
        if chip is None:
            raise _nack()
        return chip

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        self.log.append(("r", i2c_addr, register, 1))
        return self._chip(i2c_addr).read(register, 1)[0]

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        if not 1 <= length <= 32:
            raise ValueError("Desired block length over 32 bytes")  # smbus2's own limit
        self.log.append(("r", i2c_addr, register, length))
        return self._chip(i2c_addr).read(register, length)

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force: bool | None = None) -> None:
        self.log.append(("w", i2c_addr, register, value))
        self._chip(i2c_addr).write(register, [value])

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: list[int], force: bool | None = None
    ) -> None:
        if len(data) > 32:
            raise ValueError("Data length cannot exceed 32 bytes")
        self.log.append(("w", i2c_addr, register, list(data)))
        self._chip(i2c_addr).write(register, data)

    def close(self) -> None:
        self.closed = True

    def __enter__(self) -> FakeSMBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
