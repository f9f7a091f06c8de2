import struct

import pytest

from uwbnav.drivers.formats.arduino import parse_arduino_line
from uwbnav.drivers.formats.lec import parse_lec_line
from uwbnav.drivers.formats.tlv import TlvError, frame_length, parse_loc_get
from uwbnav.drivers.formats.wire import normalise_wire_id


def test_arduino_range_line():
    w = parse_arduino_line("from: 1786\t Range: 2.53 m\t RX power: -78.46 dBm\r\n")
    assert w is not None and (w.wire_id, w.range_m, w.rssi_dbm, w.fp_power_dbm) == (
        "1786",
        2.53,
        -78.46,
        None,
    )


def test_arduino_line_with_first_path_power_and_without_power():
    w = parse_arduino_line("from: 22E\t Range: 0.41 m\t RX power: -80.0 dBm\t FP power: -91.5 dBm")
    assert w is not None and w.fp_power_dbm == -91.5
    w = parse_arduino_line("from: 1786\t Range: -0.02 m")
    assert w is not None and w.range_m == -0.02


@pytest.mark.parametrize(
    "line",
    [
        "### TAG ###",
        "device address: 7D:00:22:EA:82:60:3B:9C",
        "ranging init; 1 device added ! ->  short:1786",
        "delete inactive device: 1786",
        "ets Jun  8 2016 00:22:57",
        "m\t RX power: -78.46 dBm",
        "from: 17",
        "from: zz\t Range: 2.53 m",
        "",
        "\x00\xff garbage",
    ],
)
def test_arduino_noise_is_not_a_range(line):
    assert parse_arduino_line(line) is None


LEC = "DIST,2,AN0,022E,7.94,8.03,0.00,3.44,AN1,9280,0.00,8.03,0.00,5.12,POS,6.95,5.37,-1.97,52"


def test_lec_line_with_and_without_pos():
    ws = parse_lec_line(LEC)
    assert ws is not None and [(w.wire_id, w.range_m) for w in ws] == [("22E", 3.44), ("9280", 5.12)]
    ws = parse_lec_line(LEC.split(",POS")[0])
    assert ws is not None and len(ws) == 2


@pytest.mark.parametrize(
    "line",
    [
        LEC[:-9],
        LEC + LEC,
        "DIST,x",
        "POS,1,2,3,50",
        LEC.replace("3.44", "3.4.4"),
        LEC.replace("AN1", "AN7"),
        "DIST,1,AN0,022E,7.94,8.03,0.00,nan",
    ],
)
def test_lec_merged_cut_or_garbled_lines_are_rejected(line):
    assert parse_lec_line(line) is None


def tlv_reply(ranges, err=0):
    """A dwm_loc_get reply built from (addr, mm, qf) tuples."""
    body = bytes([0x40, 0x01, err])
    if err:
        return body
    body += bytes([0x41, 0x0D]) + struct.pack("<iiiB", 1000, 2000, 0, 50)
    blk = bytes([len(ranges)]) + b"".join(
        struct.pack("<HIBiiiB", addr, mm, qf, 0, 0, 0, 90) for addr, mm, qf in ranges
    )
    return body + bytes([0x49, len(blk)]) + blk


def test_tlv_loc_get_reply_is_parsed_tlv_by_tlv():
    frame = tlv_reply([(0x022E, 3440, 100), (0x9280, 5120, 80), (0x1, 1000, 1), (0xC0DE, 7000, 0)])
    assert len(frame) == 101  # 4 anchors: 3 + 15 + 3 + 80 bytes
    assert frame_length(frame + b"\x40\x01") == 101
    ws = parse_loc_get(frame)
    assert [(w.wire_id, w.range_m, w.quality) for w in ws][:2] == [("22E", 3.44, 100.0), ("9280", 5.12, 80.0)]


def test_tlv_errors_and_broken_frames():
    with pytest.raises(TlvError, match="error 1"):
        parse_loc_get(tlv_reply([], err=1))
    assert frame_length(tlv_reply([], err=1)) == 3
    frame = tlv_reply([(0x022E, 3440, 100)])
    assert frame_length(frame[:-1]) is None
    with pytest.raises(TlvError):
        parse_loc_get(frame[:-1])
    with pytest.raises(TlvError, match="status"):
        parse_loc_get(b"\x41\x00")


def test_wire_ids_normalise():
    assert normalise_wire_id("0x022e") == normalise_wire_id("22E") == "22E"
    assert normalise_wire_id("0000") == "0"
