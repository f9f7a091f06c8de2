"""DW1000 on the Pi's SPI bus: identity probe only.

A bare DWM1000 cannot range by itself: two-way ranging needs the reply scheduled at an exact
chip time, which Linux/Python cannot meet reliably (docs/positioning.md), and every anchor needs
its own host anyway. uwbnav therefore probes the DEV_ID register (0x00, expect 0xDECA0130) to
say what is attached, and asks for a UART bridge (arduino-dw1000 on an ESP32/Arduino, or
DWM1001 PANS) for ranging.
"""

from __future__ import annotations

import logging
import struct
import time
from collections.abc import AsyncIterator, Callable
from typing import Any

from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.errors import DeviceNotFound, UnsupportedError
from uwbnav.records import Range

log = logging.getLogger(__name__)

DW1000_DEV_ID = 0xDECA0130
#: Keep SPI slow until the DW1000 PLL locks (libraries use 2 MHz).
PROBE_SPEED_HZ = 2_000_000

BRIDGE_ADVICE = (
    "full two-way ranging over SPI is not supported: connect the DWM1000 to a microcontroller running "
    "arduino-dw1000 (or use DWM1001 modules) and configure the UART bridge (uwb.backend = 'uart')"
)


def decode_dev_id(reply: bytes | list[int]) -> int:
    """DEV_ID from the 5-byte reply to a read of register 0x00 (header byte, then 4 bytes LE)."""
    b = bytes(reply)
    if len(b) != 5:
        raise DeviceNotFound(f"DW1000 probe: expected 5 reply bytes, got {len(b)}")
    return int(struct.unpack("<I", b[1:5])[0])


def describe_dev_id(dev_id: int) -> str:
    """Human description of a DEV_ID; raises DeviceNotFound when it is not a DW1000."""
    if dev_id == DW1000_DEV_ID:
        return "DW1000 (DEV_ID 0xDECA0130: tag 0xDECA, model 0x01, version 3, revision 0)"
    if dev_id in (0, 0xFFFFFFFF):
        raise DeviceNotFound(
            f"nothing answers on the SPI bus (DEV_ID 0x{dev_id:08X}): check wiring, power and the chip select"
        )
    if dev_id >> 16 == 0xDECA:
        return f"Decawave device with DEV_ID 0x{dev_id:08X} (not a DW1000 revision uwbnav knows)"
    raise DeviceNotFound(f"unexpected DEV_ID 0x{dev_id:08X}: not a DW1000 (bit errors? lower the SPI clock)")


def _open_spidev(bus: int, device: int) -> Any:
    try:
        import spidev  # lazily: hardware library, only on a Pi
    except ImportError as e:
        raise DeviceNotFound("python package spidev is not installed (apt install python3-spidev)") from e
    spi = spidev.SpiDev()
    try:
        spi.open(bus, device)
    except FileNotFoundError as e:
        raise DeviceNotFound(
            f"/dev/spidev{bus}.{device} not found: enable SPI (raspi-config nonint do_spi 0)"
        ) from e
    except PermissionError as e:
        raise DeviceNotFound(
            f"/dev/spidev{bus}.{device}: permission denied (add the user to group spi)"
        ) from e
    spi.max_speed_hz = PROBE_SPEED_HZ
    spi.mode = 0
    return spi


def probe_dw1000(bus: int = 0, device: int = 0, *, open_spi: Callable[[int, int], Any] = _open_spidev) -> str:
    """Read the DW1000 DEV_ID over spidev and describe what is attached.

    :raises DeviceNotFound: no spidev, no device node, or something other than a DW1000 answers.
    """
    spi = open_spi(bus, device)
    try:
        reply = spi.xfer2([0x00, 0, 0, 0, 0])
    except OSError as e:
        raise DeviceNotFound(f"/dev/spidev{bus}.{device}: SPI transfer failed ({e})") from e
    finally:
        close = getattr(spi, "close", None)
        if close is not None:
            close()
    return f"{describe_dev_id(decode_dev_id(reply))} on /dev/spidev{bus}.{device}"


class SpiRangeSource(RecordSource):
    """Probes the DW1000, then raises :class:`UnsupportedError`: ranging needs a UART bridge."""

    backend = "spi"

    def __init__(
        self,
        bus: int = 0,
        device: int = 0,
        *,
        clock: Clock = time.monotonic,
        open_spi: Callable[[int, int], Any] = _open_spidev,
    ) -> None:
        super().__init__(clock=clock)
        self.bus, self.device, self._open_spi = bus, device, open_spi

    async def records(self) -> AsyncIterator[Range]:  # type: ignore[override]
        """Never yields: reports what is attached and why it cannot range."""
        found = probe_dw1000(self.bus, self.device, open_spi=self._open_spi)
        self.health.state = "error"
        self.health.detail = f"{found}; {BRIDGE_ADVICE}"
        log.error("UWB SPI: %s; %s", found, BRIDGE_ADVICE)
        raise UnsupportedError(f"{found}: {BRIDGE_ADVICE}")
        yield  # pragma: no cover  (makes this an async generator)
