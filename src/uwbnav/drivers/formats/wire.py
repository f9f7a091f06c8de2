"""The value every wire-format parser produces."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class WireRange:
    """One range as the firmware reported it, before anchor-id mapping and time stamping."""

    wire_id: str  # normalised: upper-case hex/text without 0x or leading zeros
    range_m: float
    rssi_dbm: float | None = None
    fp_power_dbm: float | None = None
    quality: float | None = None


def normalise_wire_id(raw: str) -> str:
    """``"0x022e"``, ``"022E"`` and ``"22e"`` are the same short address: ``"22E"``."""
    s = str(raw).strip().upper()
    if s.startswith("0X"):
        s = s[2:]
    s = s.lstrip("0")
    return s or "0"
