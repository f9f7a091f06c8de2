"""BNO055 driver against the register-modelling fake bus (no mocks of the driver's own methods)."""

from __future__ import annotations

import asyncio
import errno
import itertools
import json
import logging
import struct

import pytest

from uwbnav.drivers import bno055_registers as reg
from uwbnav.drivers.bno055 import (
    CALIBRATION_FILE,
    LOST_AFTER_FAILURES,
    STATUS_PERIOD_S,
    Bno055Source,
    probe_bno055,
)
from uwbnav.drivers.fake_smbus import FakeBno055, FakeSMBus
from uwbnav.errors import ConfigError, DeviceNotFound
from uwbnav.records import Heading


def make_source(fake: FakeSMBus, tmp_path, **kw) -> Bno055Source:
    kw.setdefault("rate_hz", 100.0)
    return Bno055Source(
        state_dir=tmp_path, smbus_factory=fake.factory(), sleep=lambda s: None, backoff_s=(0.001, 0.01), **kw
    )


async def take(src: Bno055Source, n: int) -> list[Heading]:
    out: list[Heading] = []
    async for rec in src:
        out.append(rec)
        if len(out) >= n:
            break
    return out


async def test_cold_start_configures_chip_and_streams_heading(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=123.4, calib=(1, 3, 2, 0))
    src = make_source(bus, tmp_path, axis_remap="P2")
    recs = await take(src, 3)
    await src.close()
    assert chip.mode_name == "ndof"
    assert (chip.regs[reg.AXIS_MAP_CONFIG], chip.regs[reg.AXIS_MAP_SIGN]) == reg.AXIS_REMAP_PRESETS["P2"]
    assert chip.regs[reg.UNIT_SEL] == reg.UNIT_SEL_DEFAULT
    assert chip.resets == 1
    assert all(isinstance(r, Heading) for r in recs)
    assert recs[0].yaw_deg == pytest.approx(123.4, abs=1 / 16)
    assert recs[0].calib == (1, 3, 2, 0)
    assert src.health.state == "closed"
    assert src.health.counters["cold_starts"] == 1
    # the config registers were written while the chip was in CONFIG mode, else the chip drops them
    assert not (tmp_path / CALIBRATION_FILE).exists()


async def test_warm_start_keeps_live_calibration(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=10.0)
    chip.regs[reg.OPR_MODE] = reg.MODES["ndof"]  # the daemon restarted, the chip kept running
    src = make_source(bus, tmp_path)
    await take(src, 1)
    await src.close()
    assert chip.resets == 0
    assert src.health.counters["warm_starts"] == 1


async def test_heading_follows_chip_and_wraps(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=359.5)
    src = make_source(bus, tmp_path)
    seen = []
    async for rec in src:
        seen.append(rec.yaw_deg)
        chip.yaw_deg = (chip.yaw_deg + 30.0) % 360.0
        if len(seen) == 4:
            break
    await src.close()
    assert seen == pytest.approx([359.5, 29.5, 59.5, 89.5], abs=0.07)
    assert all(0.0 <= y < 360.0 for y in seen)


async def test_saves_offsets_once_fully_calibrated_and_restores_them(tmp_path):
    bus, chip = FakeSMBus.with_bno055(calib=(3, 3, 3, 3))
    chip.learned_offsets = struct.pack("<11h", -16, 16, 3, -200, 150, 40, 1, -2, 0, 1000, 640)
    src = make_source(bus, tmp_path)
    await take(src, 3)
    await src.close()
    doc = json.loads((tmp_path / CALIBRATION_FILE).read_text())
    assert doc["offsets"] == list(chip.learned_offsets)
    assert doc["calib"] == [3, 3, 3, 3]
    assert (doc["chip"], doc["bus"], doc["address"]) == ("bno055", 1, 0x28)
    assert src.health.counters["calibration_saved"] == 1
    assert chip.mode_name == "ndof"  # back in fusion after the CONFIG-mode read

    # next boot: a fresh (power-cycled) chip gets the bytes back, written in CONFIG mode
    bus2, chip2 = FakeSMBus.with_bno055(calib=(0, 0, 0, 0))
    src2 = make_source(bus2, tmp_path)
    await take(src2, 1)
    await src2.close()
    assert chip2.offsets == chip.learned_offsets
    assert chip2.offsets_restored
    assert src2.health.counters["calibration_restored"] == 1
    offset_writes = [e for e in bus2.log if e[0] == "w" and e[2] == reg.OFFSETS_START]
    assert len(offset_writes) == 1


GOOD_OFFSETS = list(struct.pack("<11h", -16, 16, 3, -200, 150, 40, 1, -2, 0, 1000, 640))


@pytest.mark.parametrize(
    ("content", "why"),
    [
        ('{"offsets": [1, 2, 3]}', "list of 22 bytes"),
        ('{"offsets": [1, 2', "not JSON"),
        ("", "not JSON"),
        ("[]", "list of 22 bytes"),
        (json.dumps({"chip": "mpu9250", "offsets": GOOD_OFFSETS}), "chip 'mpu9250'"),
        (json.dumps({"chip": "bno055", "address": 0x29, "offsets": GOOD_OFFSETS}), "at address 0x29"),
        (json.dumps({"chip": "bno055", "bus": 3, "offsets": GOOD_OFFSETS}), "at bus 3"),
        (json.dumps({"offsets": [255] * 18 + [0xFF, 0x7F, 0, 0]}), "radii"),
        (json.dumps({"offsets": [0] * 6 + [0x00, 0x80] + [0] * 14}), "magnetometer offsets"),
    ],
    ids=[
        "short",
        "truncated",
        "empty",
        "not-object",
        "other-chip",
        "other-address",
        "other-bus",
        "radius",
        "mag-offset",
    ],
)
async def test_bad_calibration_file_is_ignored_with_a_clear_log(tmp_path, caplog, content, why):
    (tmp_path / CALIBRATION_FILE).write_text(content)
    bus, chip = FakeSMBus.with_bno055(yaw_deg=12.0)
    src = make_source(bus, tmp_path)
    with caplog.at_level(logging.WARNING, logger="uwbnav.drivers.bno055"):
        recs = await take(src, 1)
    await src.close()
    assert recs[0].yaw_deg == pytest.approx(12.0, abs=0.07)
    assert not chip.offsets_restored
    assert src.health.counters["calibration_file_bad"] == 1
    msgs = [r.getMessage() for r in caplog.records]
    assert any(CALIBRATION_FILE in m and why in m for m in msgs), msgs


async def test_older_file_without_identity_keys_still_restores(tmp_path):
    (tmp_path / CALIBRATION_FILE).write_text(json.dumps({"offsets": GOOD_OFFSETS}))
    bus, chip = FakeSMBus.with_bno055()
    src = make_source(bus, tmp_path)
    await take(src, 1)
    await src.close()
    assert chip.offsets == bytes(GOOD_OFFSETS) and src.health.counters["calibration_restored"] == 1


async def test_offsets_the_chip_refuses_do_not_block_the_start(tmp_path):
    (tmp_path / CALIBRATION_FILE).write_text(json.dumps({"chip": "bno055", "offsets": GOOD_OFFSETS}))
    bus, chip = FakeSMBus.with_bno055(yaw_deg=250.0)
    chip.reject_offsets = True
    src = make_source(bus, tmp_path)
    rec = await asyncio.wait_for(anext(aiter(src)), 5.0)
    await src.close()
    assert rec.yaw_deg == pytest.approx(250.0, abs=0.07)
    assert src.health.counters["calibration_rejected"] == 1
    assert src.health.counters["cold_starts"] == 1 and "reconnects" not in src.health.counters
    assert chip.mode_name == "ndof"


async def test_unwritable_state_dir_only_costs_the_saved_file(tmp_path):
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("a file where the state directory should be")
    bus, _chip = FakeSMBus.with_bno055(yaw_deg=5.0, calib=(3, 3, 3, 3))
    src = make_source(bus, blocker)
    recs = await take(src, 3)
    await src.close()
    assert len(recs) == 3 and src.health.state == "closed"
    assert src.health.counters["calibration_save_failed"] == 1
    assert "calibration_saved" not in src.health.counters


async def test_calibration_file_option_overrides_the_state_dir(tmp_path):
    where = tmp_path / "elsewhere" / "helmet-imu.json"
    bus, _chip = FakeSMBus.with_bno055(calib=(3, 3, 3, 3))
    src = make_source(bus, tmp_path, calibration_file=where)
    await take(src, 2)
    await src.close()
    assert where.is_file() and not (tmp_path / CALIBRATION_FILE).exists()


async def test_warm_start_requires_degrees_and_normal_power(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=180.0)
    chip.regs[reg.OPR_MODE] = reg.MODES["ndof"]
    chip.regs[reg.UNIT_SEL] = 0x04  # Euler in radians: someone else configured the chip
    src = make_source(bus, tmp_path)
    rec = (await take(src, 1))[0]
    await src.close()
    assert src.health.counters.get("warm_starts", 0) == 0 and src.health.counters["cold_starts"] == 1
    assert chip.regs[reg.UNIT_SEL] == reg.UNIT_SEL_DEFAULT
    assert rec.yaw_deg == pytest.approx(180.0, abs=0.07)


async def test_errno_121_is_retried_without_losing_samples(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=45.0)
    src = make_source(bus, tmp_path)
    n = 0
    async for _rec in src:
        n += 1
        if n == 1:
            chip.fail_next(2)  # two NACKs: the third attempt of the same transaction succeeds
        if n == 3:
            break
    await src.close()
    assert src.health.counters["retries"] >= 2
    assert src.health.counters.get("failed_samples", 0) == 0


async def test_disconnect_goes_degraded_then_lost_then_recovers(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=90.0, calib=(2, 3, 3, 1))
    src = make_source(bus, tmp_path)
    states: list[str] = []
    it = aiter(src)
    await anext(it)
    assert src.health.state == "ok"
    chip.disconnect()
    chip.yaw_deg = 100.0
    # drive the source while disconnected: it yields nothing, so watch its health from outside
    task = asyncio.ensure_future(anext(it))
    for _ in range(2000):
        await asyncio.sleep(0.001)
        if not states or states[-1] != src.health.state:
            states.append(src.health.state)
        if src.health.state == "lost" and src.health.counters.get("reconnects", 0) >= 2:
            break
    assert "degraded" in states and states[-1] == "lost"
    assert "i2cdetect" in src.health.detail
    chip.reconnect()
    rec = await asyncio.wait_for(task, 5.0)
    assert rec.yaw_deg == pytest.approx(100.0, abs=0.07)
    assert src.health.state == "ok" and "recovered" in src.health.detail
    assert src.health.counters["failed_samples"] >= LOST_AFTER_FAILURES
    assert bus.opens >= 2  # the bus was closed and reopened
    await src.close()


async def test_brownout_reset_is_detected_and_chip_reconfigured(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=200.0, calib=(3, 3, 3, 3))
    # a clock that moves a quarter of the status period per reading: status reads come every few samples
    ticks = itertools.count()
    src = make_source(bus, tmp_path, axis_remap="P4", clock=lambda: next(ticks) * STATUS_PERIOD_S / 4)
    it = aiter(src)
    for _ in range(2):
        await anext(it)
    saved = (tmp_path / CALIBRATION_FILE).exists()
    chip.brownout()
    assert chip.mode_name == "config"
    # after the reset the chip reads CONFIG mode; the driver notices on its next status read
    rec = await asyncio.wait_for(anext(it), 5.0)
    await src.close()
    assert saved
    assert src.health.counters["chip_resets"] == 1
    assert chip.mode_name == "ndof"
    assert (chip.regs[reg.AXIS_MAP_CONFIG], chip.regs[reg.AXIS_MAP_SIGN]) == reg.AXIS_REMAP_PRESETS["P4"]
    assert chip.offsets_restored  # the saved profile went back in
    assert rec.yaw_deg == pytest.approx(200.0, abs=0.07)


async def test_bit_flip_glitches_are_dropped(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=30.0)
    chip.seed(7)
    src = make_source(bus, tmp_path)
    it = aiter(src)
    first = await anext(it)
    chip.glitch_next(40)  # every block read for a while has one byte with bit 7 flipped
    got = [await anext(it) for _ in range(5)]
    await src.close()
    assert first.yaw_deg == pytest.approx(30.0, abs=0.07)
    # every emitted heading is either true or within the small error a flipped low byte can cause
    for rec in got:
        assert abs((rec.yaw_deg - 30.0 + 180) % 360 - 180) <= 8.0 + 0.07
    assert src.health.counters["glitches"] >= 1


async def test_wrong_chip_id_raises_device_not_found(tmp_path):
    bus, chip = FakeSMBus.with_bno055()
    chip.regs[reg.CHIP_ID] = 0x55
    src = make_source(bus, tmp_path)
    with pytest.raises(DeviceNotFound, match="chip id 0x55"):
        await take(src, 1)
    await src.close()


async def test_missing_bus_raises_clear_error(tmp_path):
    bus, _chip = FakeSMBus.with_bno055()
    src = make_source(bus, tmp_path, bus=3)
    with pytest.raises(DeviceNotFound, match=r"/dev/i2c-3.*do_i2c"):
        await take(src, 1)
    await src.close()


def test_bad_parameters_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="axis_remap"):
        Bno055Source(state_dir=tmp_path, axis_remap="P9")
    with pytest.raises(ConfigError, match="same source"):
        Bno055Source(state_dir=tmp_path, axis_remap=(0x00, 0))
    with pytest.raises(ConfigError, match="mode"):
        Bno055Source(state_dir=tmp_path, mode="acconly")
    with pytest.raises(ConfigError, match="rate_hz"):
        Bno055Source(state_dir=tmp_path, rate_hz=0)


def test_probe_reports_chip_self_test_calibration_and_heading():
    bus, _chip = FakeSMBus.with_bno055(yaw_deg=77.0, calib=(3, 3, 2, 1))
    out = probe_bno055(1, 0x28, smbus_factory=bus.factory(), sleep=lambda s: None)
    assert out["ok"] is True
    assert out["chip_id"] == "0xa0"
    assert out["self_test"]["passed"] is True
    assert out["calib"] == {"sys": 3, "gyro": 3, "accel": 2, "mag": 1}
    assert out["heading_deg"] == pytest.approx(77.0, abs=0.07)
    assert "CONFIG" in out["note"]
    json.dumps(out)


def test_probe_wrong_address_reports_instead_of_raising():
    bus, _chip = FakeSMBus.with_bno055()
    out = probe_bno055(1, 0x29, smbus_factory=bus.factory(), sleep=lambda s: None)
    assert out["ok"] is False and "0x29" in out["error"]


def test_fake_chip_models_config_only_writes_and_axis_map_rejection():
    chip = FakeBno055()
    bus = FakeSMBus(chips={0x28: chip})
    bus.write_byte_data(0x28, reg.OPR_MODE, reg.MODES["ndof"])
    assert bus.read_byte_data(0x28, reg.OPR_MODE) == reg.MODES["ndof"]
    bus.write_byte_data(0x28, reg.AXIS_MAP_SIGN, 0x05)  # ignored outside CONFIG
    assert bus.read_byte_data(0x28, reg.AXIS_MAP_SIGN) == 0x00
    bus.write_byte_data(0x28, reg.OPR_MODE, reg.MODES["config"])
    assert bus.read_i2c_block_data(0x28, reg.EUL_HEADING, 14) == [0] * 14  # no data in CONFIG
    bus.write_byte_data(0x28, reg.AXIS_MAP_CONFIG, 0x00)  # X, Y, Z all from X: rejected
    assert bus.read_byte_data(0x28, reg.AXIS_MAP_CONFIG) == 0x24
    chip.fail_next(1, errno.EIO)
    with pytest.raises(OSError) as exc:
        bus.read_byte_data(0x28, reg.CHIP_ID)
    assert exc.value.errno == errno.EIO
    with pytest.raises(OSError) as exc:
        bus.read_byte_data(0x30, reg.CHIP_ID)
    assert exc.value.errno == errno.EREMOTEIO


async def test_linear_acceleration_rides_with_the_heading_in_one_read(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=45.0)
    chip.lin_acc_mps2 = (0.25, -1.5, 2.37)
    src = make_source(bus, tmp_path)
    first = await take(src, 1)
    chip.lin_acc_mps2 = (-0.01, 0.0, -9.99)
    second = await take(src, 1)
    await src.close()
    assert first[0].lin_acc_mps2 == pytest.approx((0.25, -1.5, 2.37), abs=0.005)
    assert second[0].lin_acc_mps2 == pytest.approx((-0.01, 0.0, -9.99), abs=0.005)
    # one 20-byte transaction from EUL_HEADING carries heading, quaternion and LIA_Data
    data_reads = [e for e in bus.log if e[0] == "r" and e[2] == reg.EUL_HEADING]
    assert data_reads and all(e[3] == reg.SAMPLE_BLOCK_LEN == 20 for e in data_reads)
    assert not any(e[0] == "r" and e[2] == reg.LIA_X for e in bus.log)


def test_lin_acc_registers_are_little_endian_at_100_lsb_per_mps2():
    bus, chip = FakeSMBus.with_bno055()
    chip.regs[reg.OPR_MODE] = reg.MODES["ndof"]
    chip.lin_acc_mps2 = (1.0, -2.56, 0.0)
    raw = bus.read_i2c_block_data(0x28, reg.LIA_X, 6)
    assert raw == [100, 0, 0x00, 0xFF, 0, 0]  # 100 = 0x0064; -256 = 0xFF00, LSB first
    assert reg.decode_lin_acc(raw) == (1.0, -2.56, 0.0)
    chip.regs[reg.OPR_MODE] = reg.MODES["config"]
    assert bus.read_i2c_block_data(0x28, reg.LIA_X, 6) == [0] * 6  # no data in CONFIG mode


async def test_impossible_linear_acceleration_drops_only_the_acceleration(tmp_path):
    bus, chip = FakeSMBus.with_bno055(yaw_deg=90.0)
    chip.lin_acc_mps2 = (0.0, 0.0, -300.0)  # what a flipped sign bit of a small value reads
    src = make_source(bus, tmp_path)
    recs = await take(src, 2)
    await src.close()
    assert [r.yaw_deg for r in recs] == [pytest.approx(90.0, abs=0.1)] * 2
    assert all(r.lin_acc_mps2 is None for r in recs)
    assert src.health.counters["lin_acc_glitches"] == 2
