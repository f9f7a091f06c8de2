"""Wire formats of the UWB UART bridges (docs/hardware.md section 3): pure parsers, no I/O.

Each parser turns bytes or a text line into :class:`WireRange` values keyed by the id the
firmware prints; the UART driver maps those ids to configured anchors.
"""

from uwbnav.drivers.formats.wire import WireRange, normalise_wire_id

__all__ = ["WireRange", "normalise_wire_id"]
