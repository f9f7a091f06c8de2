"""arduino-dw1000 ``DW1000Ranging_TAG`` style lines (also the Makerfabs ESP32 UWB examples).

``from: 1786\\t Range: 2.53 m\\t RX power: -78.46 dBm`` (CRLF). The short address is hex
without zero padding. A first-path power field ``FP power: -80.1 dBm`` is accepted when a
modified firmware adds it (for the NLOS power-gap test). Everything else (boot text, ``device
address:``, ``ranging init``, ``delete inactive device``, half lines) is not a range.
"""

from __future__ import annotations

import re

from uwbnav.drivers.formats.wire import WireRange, normalise_wire_id

_LINE = re.compile(
    r"^from:\s*(?P<id>[0-9A-Fa-f]+)\s+Range:\s*(?P<r>-?\d+(?:\.\d+)?)\s*m"
    r"(?:\s+RX power:\s*(?P<rx>-?\d+(?:\.\d+)?)\s*dBm)?"
    r"(?:\s+FP power:\s*(?P<fp>-?\d+(?:\.\d+)?)\s*dBm)?"
)


def parse_arduino_line(line: str) -> WireRange | None:
    """The range on one line, or ``None`` when the line is not a (complete) range line."""
    m = _LINE.match(line.strip())
    if m is None:
        return None
    rx, fp = m.group("rx"), m.group("fp")
    return WireRange(
        wire_id=normalise_wire_id(m.group("id")),
        range_m=float(m.group("r")),
        rssi_dbm=float(rx) if rx is not None else None,
        fp_power_dbm=float(fp) if fp is not None else None,
    )
