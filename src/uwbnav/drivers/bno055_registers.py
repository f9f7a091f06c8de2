"""BNO055 register map, mode codes, scales and decoders (Bosch BST-BNO055-DS000 rev 1.4, page 0).

Shared by the driver (:mod:`uwbnav.drivers.bno055`) and the fake chip
(:mod:`uwbnav.drivers.fake_smbus`) so both speak the same register language.
"""

from __future__ import annotations

import math
import struct

from uwbnav.errors import ConfigError

CHIP_ID_VALUE = 0xA0
#: the accelerometer, magnetometer and gyro dies report these ids at 0x01..0x03
ACC_ID_VALUE = 0xFB
MAG_ID_VALUE = 0x32
GYR_ID_VALUE = 0x0F

# page 0 registers
CHIP_ID = 0x00
ACC_ID = 0x01
MAG_ID = 0x02
GYR_ID = 0x03
SW_REV_LSB = 0x04
SW_REV_MSB = 0x05
BL_REV = 0x06
PAGE_ID = 0x07
EUL_HEADING = 0x1A  # heading, roll, pitch: int16 LE each
QUA_W = 0x20  # w, x, y, z: int16 LE each
LIA_X = 0x28  # linear acceleration (gravity removed) x, y, z: int16 LE each
GRV_X = 0x2E
TEMP = 0x34
CALIB_STAT = 0x35
ST_RESULT = 0x36
SYS_STATUS = 0x39
SYS_ERR = 0x3A
UNIT_SEL = 0x3B
OPR_MODE = 0x3D
PWR_MODE = 0x3E
SYS_TRIGGER = 0x3F
TEMP_SOURCE = 0x40
AXIS_MAP_CONFIG = 0x41
AXIS_MAP_SIGN = 0x42
OFFSETS_START = 0x55  # ACC_OFFSET x,y,z; MAG_OFFSET x,y,z; GYR_OFFSET x,y,z; ACC_RADIUS; MAG_RADIUS
OFFSETS_LEN = 22

#: heading+roll+pitch (6 bytes) and the quaternion (8 bytes) are adjacent: one 14-byte block read
FUSION_BLOCK_LEN = QUA_W + 8 - EUL_HEADING
#: the linear acceleration follows the quaternion: Euler + quaternion + LIA_Data is one 20-byte
#: read, so the acceleration costs no extra transaction (6 bytes, ~5 ms at a 10 kHz bus)
LIA_LEN = 6
SAMPLE_BLOCK_LEN = LIA_X + LIA_LEN - EUL_HEADING
#: CALIB_STAT .. OPR_MODE in one 9-byte read: calibration, self-test, system status/error, mode
STATUS_BLOCK_LEN = OPR_MODE + 1 - CALIB_STAT

SYS_TRIGGER_RST_SYS = 0x20
SYS_TRIGGER_SELF_TEST = 0x01
PWR_MODE_NORMAL = 0x00
#: degrees, dps, m/s², °C; bit 7 (orientation convention) left 0: the datasheet is self-contradictory
#: about it and it only changes the sign of pitch, never the heading we use.
UNIT_SEL_DEFAULT = 0x00
SYS_STATUS_FUSION_RUNNING = 5
SYS_STATUS_ERROR = 1

MODES: dict[str, int] = {
    "config": 0x00,
    "acconly": 0x01,
    "magonly": 0x02,
    "gyroonly": 0x03,
    "accmag": 0x04,
    "accgyro": 0x05,
    "maggyro": 0x06,
    "amg": 0x07,
    "imu": 0x08,
    "compass": 0x09,
    "m4g": 0x0A,
    "ndof_fmc_off": 0x0B,
    "ndof": 0x0C,
}
MODE_NAMES = {v: k for k, v in MODES.items()}
#: modes whose fusion output includes a heading
FUSION_MODES = ("imu", "compass", "m4g", "ndof_fmc_off", "ndof")

#: datasheet §3.4 placement presets: (AXIS_MAP_CONFIG, AXIS_MAP_SIGN)
AXIS_REMAP_PRESETS: dict[str, tuple[int, int]] = {
    "P0": (0x21, 0x04),
    "P1": (0x24, 0x00),
    "P2": (0x24, 0x06),
    "P3": (0x21, 0x02),
    "P4": (0x24, 0x03),
    "P5": (0x21, 0x01),
    "P6": (0x21, 0x07),
    "P7": (0x24, 0x05),
}

EULER_LSB_PER_DEG = 16.0
QUAT_LSB = float(1 << 14)
#: accelerometer, gravity and linear acceleration in m/s² (UNIT_SEL bit 0 = 0): 1 m/s² = 100 LSB
ACC_LSB_PER_MPS2 = 100.0

#: which sensors must read 3 before the calibration is worth saving, per mode (docs/devices.md)
_NEEDS_CALIBRATED = {
    "ndof": ("sys", "gyro", "accel", "mag"),
    "ndof_fmc_off": ("sys", "gyro", "accel", "mag"),
    "m4g": ("accel", "mag"),
    "compass": ("accel", "mag"),
    "imu": ("gyro", "accel"),
}


def axis_map_valid(config: int) -> bool:
    """True when AXIS_MAP_CONFIG sends X, Y and Z to three different source axes (the chip rejects others)."""
    sources = {(config >> shift) & 0x03 for shift in (0, 2, 4)}
    return sources == {0, 1, 2} and config & ~0x3F == 0


def resolve_axis_remap(remap: str | tuple[int, int]) -> tuple[int, int]:
    """Turn a preset name ("P0".."P7") or a raw (config, sign) pair into register values.

    Raises :class:`ConfigError` for an unknown preset or a mapping the chip would reject.
    """
    if isinstance(remap, str):
        key = remap.strip().upper()
        if key not in AXIS_REMAP_PRESETS:
            raise ConfigError(
                f"BNO055 axis_remap {remap!r} is not a placement preset; use one of "
                f"{', '.join(AXIS_REMAP_PRESETS)} or a [config, sign] pair"
            )
        return AXIS_REMAP_PRESETS[key]
    try:
        config, sign = (int(v) for v in remap)
    except (TypeError, ValueError) as exc:
        raise ConfigError(
            f"BNO055 axis_remap must be a preset name or [config, sign], got {remap!r}"
        ) from exc
    if not axis_map_valid(config):
        raise ConfigError(
            f"BNO055 axis_remap config 0x{config:02x} maps two axes to the same source; the chip would reject it"
        )
    if not 0 <= sign <= 0x07:
        raise ConfigError(f"BNO055 axis_remap sign 0x{sign:02x} must be 0..7 (bits: X=4, Y=2, Z=1)")
    return config, sign


def resolve_mode(mode: str) -> int:
    """Register value of a fusion mode name; :class:`ConfigError` for a mode without a heading."""
    key = mode.strip().lower()
    if key not in FUSION_MODES:
        raise ConfigError(f"BNO055 mode {mode!r} gives no heading; use one of {', '.join(FUSION_MODES)}")
    return MODES[key]


def decode_calib(stat: int) -> tuple[int, int, int, int]:
    """CALIB_STAT byte → (sys, gyro, accel, mag), each 0 (uncalibrated) .. 3 (calibrated)."""
    return ((stat >> 6) & 3, (stat >> 4) & 3, (stat >> 2) & 3, stat & 3)


def encode_calib(calib: tuple[int, int, int, int]) -> int:
    """Inverse of :func:`decode_calib`."""
    s, g, a, m = (max(0, min(3, int(v))) for v in calib)
    return (s << 6) | (g << 4) | (a << 2) | m


def is_fully_calibrated(mode: str, calib: tuple[int, int, int, int]) -> bool:
    """True when every sensor the mode relies on reports level 3."""
    levels = dict(zip(("sys", "gyro", "accel", "mag"), calib, strict=True))
    return all(levels[k] == 3 for k in _NEEDS_CALIBRATED.get(mode, ("sys", "gyro", "accel", "mag")))


def decode_fusion_block(
    data: bytes | list[int],
) -> tuple[float, float, float, tuple[float, float, float, float]]:
    """14 bytes from 0x1A → (heading_deg, roll_deg, pitch_deg, (w, x, y, z))."""
    h, r, p, w, x, y, z = struct.unpack("<7h", bytes(data))
    q = (w / QUAT_LSB, x / QUAT_LSB, y / QUAT_LSB, z / QUAT_LSB)
    return h / EULER_LSB_PER_DEG, r / EULER_LSB_PER_DEG, p / EULER_LSB_PER_DEG, q


def encode_fusion_block(heading_deg: float, roll_deg: float, pitch_deg: float) -> bytes:
    """The bytes a chip reports for an orientation: Euler angles plus a consistent unit quaternion.

    The quaternion is the z-y-x rotation with yaw = -heading (heading grows clockwise seen from above).
    """
    yaw, pitch, roll = (math.radians(v) for v in (-heading_deg, pitch_deg, roll_deg))
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    q = (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )

    def lsb(v: float, scale: float) -> int:
        return max(-32768, min(32767, round(v * scale)))

    return struct.pack(
        "<7h",
        lsb(heading_deg % 360.0, EULER_LSB_PER_DEG),
        lsb(roll_deg, EULER_LSB_PER_DEG),
        lsb(pitch_deg, EULER_LSB_PER_DEG),
        *(lsb(c, QUAT_LSB) for c in q),
    )


def decode_lin_acc(data: bytes | list[int]) -> tuple[float, float, float]:
    """6 bytes from 0x28 (LIA_Data x, y, z, int16 LE) → linear acceleration in m/s²."""
    x, y, z = struct.unpack("<3h", bytes(data))
    return x / ACC_LSB_PER_MPS2, y / ACC_LSB_PER_MPS2, z / ACC_LSB_PER_MPS2


def encode_lin_acc(xyz: tuple[float, float, float]) -> bytes:
    """Inverse of :func:`decode_lin_acc` (clipped to the int16 register range)."""
    return struct.pack("<3h", *(max(-32768, min(32767, round(v * ACC_LSB_PER_MPS2))) for v in xyz))


def self_test_bits(st_result: int) -> dict[str, bool]:
    """ST_RESULT → pass flags per die (bit 0 accel, 1 mag, 2 gyro, 3 MCU)."""
    return {
        "accel": bool(st_result & 0x01),
        "mag": bool(st_result & 0x02),
        "gyro": bool(st_result & 0x04),
        "mcu": bool(st_result & 0x08),
    }
