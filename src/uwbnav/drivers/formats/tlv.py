"""DWM1001 binary TLV API, ``dwm_loc_get`` (request ``0C 00``).

Reply: ``40 01 <err>`` then ``41 0D`` (position: x, y, z int32 LE mm + qf uint8) then
``49 LL N`` + N × 20 bytes {addr uint16 LE, distance uint32 LE mm, qf uint8, x, y, z int32 mm,
pos qf uint8} on a tag (``48`` + N × 13 bytes {8-byte addr, uint32 mm, qf} on an anchor node).
Frames are parsed TLV by TLV from their length bytes; no fixed sizes are assumed.
"""

from __future__ import annotations

import struct

from uwbnav.drivers.formats.wire import WireRange

LOC_GET_REQUEST = bytes([0x0C, 0x00])
_STATUS = 0x40
_POS = 0x41
_RANGES_TAG = 0x49
_RANGES_ANCHOR = 0x48
ERRORS = {
    1: "unknown command or broken TLV frame",
    2: "internal error",
    3: "invalid parameter",
    4: "busy",
    5: "operation not permitted",
}


class TlvError(ValueError):
    """A TLV reply that cannot be used (the driver counts it and polls again)."""


def split_tlvs(frame: bytes) -> list[tuple[int, bytes]]:
    """Cut a reply into (type, value) pairs; raises :class:`TlvError` if a length overruns."""
    out: list[tuple[int, bytes]] = []
    i = 0
    while i < len(frame):
        if i + 2 > len(frame):
            raise TlvError(f"TLV header cut off at byte {i}")
        typ, ln = frame[i], frame[i + 1]
        if i + 2 + ln > len(frame):
            raise TlvError(f"TLV type 0x{typ:02X} claims {ln} bytes, only {len(frame) - i - 2} follow")
        out.append((typ, bytes(frame[i + 2 : i + 2 + ln])))
        i += 2 + ln
    return out


def frame_length(buf: bytes) -> int | None:
    """Bytes of a complete ``dwm_loc_get`` reply at the start of ``buf``, or None if more are needed.

    A reply is the status TLV plus, when the status is OK, the position and range TLVs.
    """
    need = 0
    tlvs = 0
    while True:
        if len(buf) < need + 2:
            return None
        ln = buf[need + 1]
        need += 2 + ln
        tlvs += 1
        if len(buf) < need:
            return None
        if tlvs == 1 and (buf[0] != _STATUS or ln != 1 or buf[2] != 0):
            return need  # an error status has no body
        if tlvs == 3:
            return need


def parse_loc_get(frame: bytes) -> list[WireRange]:
    """The ranges in one ``dwm_loc_get`` reply; raises :class:`TlvError` on an error or broken frame."""
    tlvs = split_tlvs(frame)
    if not tlvs or tlvs[0][0] != _STATUS or len(tlvs[0][1]) != 1:
        raise TlvError("reply does not start with the status TLV 40 01")
    err = tlvs[0][1][0]
    if err != 0:
        raise TlvError(f"device answered error {err} ({ERRORS.get(err, 'unknown')})")
    out: list[WireRange] = []
    for typ, val in tlvs[1:]:
        if typ == _RANGES_TAG:
            out.extend(_ranges(val, 20, lambda b: f"{struct.unpack_from('<H', b)[0]:X}", 2))
        elif typ == _RANGES_ANCHOR:
            out.extend(_ranges(val, 13, lambda b: b[:8][::-1].hex().upper().lstrip("0") or "0", 8))
    return out


def _ranges(val: bytes, size: int, addr, addr_len: int) -> list[WireRange]:
    if not val:
        raise TlvError("range TLV without a count byte")
    n = val[0]
    if len(val) != 1 + n * size:
        raise TlvError(f"range TLV says {n} anchors but holds {len(val) - 1} bytes (expected {n * size})")
    out = []
    for k in range(n):
        b = val[1 + k * size : 1 + (k + 1) * size]
        dist_mm, qf = struct.unpack_from("<IB", b, addr_len)
        out.append(WireRange(wire_id=addr(b), range_m=dist_mm / 1000.0, quality=float(qf)))
    return out
