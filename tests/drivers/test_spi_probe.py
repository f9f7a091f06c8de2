import pytest

from uwbnav.drivers.spi import SpiRangeSource, decode_dev_id, probe_dw1000
from uwbnav.errors import DeviceNotFound, UnsupportedError


class FakeSpi:
    def __init__(self, reply):
        self.reply, self.sent, self.closed = reply, None, False

    def xfer2(self, data):
        self.sent = list(data)
        return list(self.reply)

    def close(self):
        self.closed = True


def test_dev_id_is_little_endian_after_the_header():
    assert decode_dev_id([0x00, 0x30, 0x01, 0xCA, 0xDE]) == 0xDECA0130


def test_probe_reports_a_dw1000():
    spi = FakeSpi([0, 0x30, 0x01, 0xCA, 0xDE])
    msg = probe_dw1000(0, 0, open_spi=lambda b, d: spi)
    assert "DW1000" in msg and "/dev/spidev0.0" in msg
    assert spi.sent == [0x00, 0, 0, 0, 0] and spi.closed


@pytest.mark.parametrize(
    ("reply", "needle"),
    [
        ([0, 0, 0, 0, 0], "nothing answers"),
        ([0, 0xFF, 0xFF, 0xFF, 0xFF], "nothing answers"),
        ([0, 0x12, 0x34, 0x56, 0x78], "not a DW1000"),
    ],
)
def test_probe_says_what_is_wrong(reply, needle):
    with pytest.raises(DeviceNotFound, match=needle):
        probe_dw1000(open_spi=lambda b, d: FakeSpi(reply))


async def test_spi_source_probes_then_asks_for_a_uart_bridge():
    src = SpiRangeSource(open_spi=lambda b, d: FakeSpi([0, 0x30, 0x01, 0xCA, 0xDE]))
    with pytest.raises(UnsupportedError, match="UART bridge"):
        async for _ in src:
            pass
    assert "DW1000" in src.health.detail


def test_without_spidev_or_device_the_error_is_clear():
    # On a PC there is no spidev module or /dev/spidev node: either way a DeviceNotFound with advice.
    with pytest.raises(DeviceNotFound, match="spidev"):
        probe_dw1000(7, 7)
