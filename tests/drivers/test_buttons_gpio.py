"""GpioButtonPanel on real gpiozero Buttons over MockFactory pins (pull-up wiring: low = pressed)."""

from __future__ import annotations

import asyncio
import threading

import pytest
from gpiozero.pins.mock import MockFactory

from uwbnav.drivers.buttons import GpioButtonPanel
from uwbnav.errors import ConfigError, DeviceError, DeviceNotFound
from uwbnav.records import ButtonEvent


@pytest.fixture
def factory():
    f = MockFactory()
    yield f
    f.reset()


async def started(panel: GpioButtonPanel) -> tuple[object, asyncio.Task]:
    it = aiter(panel)
    task = asyncio.ensure_future(anext(it))
    for _ in range(100):
        if panel.health.state == "ok":
            break
        await asyncio.sleep(0)
    assert panel.health.state == "ok"
    return it, task


async def next_event(it, task=None, timeout_s: float = 3.0) -> ButtonEvent:
    return await asyncio.wait_for(task if task is not None else anext(it), timeout_s)


async def test_short_press_is_one_press(factory):
    panel = GpioButtonPanel(bounce_s=0.01, hold_s=10.0, pin_factory=factory)
    it, task = await started(panel)
    pin = factory.pin(27)
    pin.drive_low()
    await asyncio.sleep(0.03)
    pin.drive_high()
    ev = await next_event(it, task)
    assert (ev.button, ev.action) == ("start", "press")
    assert panel.health.counters["press"] == 1
    await panel.close()


async def test_contact_bounce_gives_one_press(factory):
    panel = GpioButtonPanel(bounce_s=0.02, hold_s=10.0, pin_factory=factory)
    it, task = await started(panel)
    pin = factory.pin(17)
    for _ in range(5):  # chatter: all edges land before the loop runs once
        pin.drive_low()
        pin.drive_high()
    pin.drive_low()
    await asyncio.sleep(0.05)
    for _ in range(3):  # chatter on release too, ending released
        pin.drive_high()
        pin.drive_low()
    pin.drive_high()
    ev = await next_event(it, task)
    assert (ev.button, ev.action) == ("select", "press")
    assert panel.health.counters["edges"] == 18
    # a chatter burst that ends where it started is no press at all
    pin.drive_low()
    pin.drive_high()
    await asyncio.sleep(0.05)
    assert panel.health.counters.get("bounces", 0) >= 1
    assert panel.health.counters["press"] == 1
    await panel.close()


async def test_long_press_is_a_hold_and_not_also_a_press(factory):
    # hold_s leaves a wide margin over the 30 ms short press below, so a loaded machine cannot turn it
    # into a hold; nothing here compares wall-clock durations
    panel = GpioButtonPanel(bounce_s=0.01, hold_s=0.4, pin_factory=factory)
    it, task = await started(panel)
    pin = factory.pin(22)
    pin.drive_low()
    ev = await next_event(it, task)
    assert (ev.button, ev.action) == ("cancel", "hold")
    pin.drive_high()
    await asyncio.sleep(0.05)
    assert panel.health.counters.get("press", 0) == 0
    # the next short press is a press again
    pin.drive_low()
    await asyncio.sleep(0.03)
    pin.drive_high()
    ev = await next_event(it)
    assert (ev.button, ev.action) == ("cancel", "press")
    await panel.close()


async def test_edges_from_another_thread_cross_into_the_loop(factory):
    panel = GpioButtonPanel(
        {"select": "GPIO5", "start": "GPIO6"}, bounce_s=0.01, hold_s=10.0, pin_factory=factory
    )
    it, task = await started(panel)
    loop_thread = threading.get_ident()
    seen_threads = []
    orig = panel._edge

    def spy(name, level):
        seen_threads.append(threading.get_ident())
        orig(name, level)

    panel._edge = spy  # observe only: the real handler still runs

    def drive(level_low: bool) -> None:
        pin = factory.pin(6)
        pin.drive_low() if level_low else pin.drive_high()

    for level_low in (True, False):  # press and release, each from a foreign thread
        t = threading.Thread(target=drive, args=(level_low,))
        t.start()
        t.join()
        await asyncio.sleep(0.05)
    ev = await next_event(it, task)
    assert (ev.button, ev.action) == ("start", "press")
    assert len(seen_threads) == 2 and all(tid == loop_thread for tid in seen_threads)
    await panel.close()


async def test_close_releases_pins_and_ends_iteration(factory):
    panel = GpioButtonPanel(pin_factory=factory)
    _it, task = await started(panel)
    await panel.close()
    with pytest.raises(StopAsyncIteration):
        await asyncio.wait_for(task, 1.0)
    again = GpioButtonPanel(pin_factory=factory)  # the same pins are free again
    _it2, task2 = await started(again)
    await again.close()
    with pytest.raises(StopAsyncIteration):
        await asyncio.wait_for(task2, 1.0)


async def test_pin_in_use_is_a_device_error(factory):
    from gpiozero import Button

    squatter = Button(17, pin_factory=factory)
    panel = GpioButtonPanel(pin_factory=factory)
    with pytest.raises(DeviceError, match="select pin 17"):
        await anext(aiter(panel))
    squatter.close()
    await panel.close()


def test_bad_configuration_is_rejected():
    with pytest.raises(ConfigError, match="unknown button"):
        GpioButtonPanel({"select": 17, "help": 5})
    with pytest.raises(ConfigError, match="both on pin"):
        GpioButtonPanel({"select": 17, "start": "GPIO17"})
    with pytest.raises(ConfigError, match="hold_s"):
        GpioButtonPanel(hold_s=0.1)


async def test_buttons_are_independent_a_hold_on_one_and_a_press_on_another(factory):
    panel = GpioButtonPanel(bounce_s=0.01, hold_s=0.4, pin_factory=factory)
    it, task = await started(panel)
    select, start = factory.pin(17), factory.pin(27)
    select.drive_low()  # held down throughout
    start.drive_low()
    await asyncio.sleep(0.03)
    start.drive_high()
    first = await next_event(it, task)
    second = await next_event(it)
    select.drive_high()
    await asyncio.sleep(0.03)
    assert [(e.button, e.action) for e in (first, second)] == [("start", "press"), ("select", "hold")]
    assert first.t <= second.t
    assert panel.health.counters["press"] == 1 and panel.health.counters["hold"] == 1
    await panel.close()


async def test_press_in_progress_at_close_emits_nothing(factory):
    panel = GpioButtonPanel(bounce_s=0.01, hold_s=0.15, pin_factory=factory)
    _it, task = await started(panel)
    pin = factory.pin(22)
    pin.drive_low()
    await asyncio.sleep(0.03)  # settled: the hold timer is running
    await panel.close()
    await asyncio.sleep(0.2)  # past hold_s: the cancelled timer must not fire
    with pytest.raises(StopAsyncIteration):
        await asyncio.wait_for(task, 1.0)
    assert "hold" not in panel.health.counters
    assert panel.health.state == "closed"


async def test_missing_pin_library_is_device_not_found_with_the_fix(monkeypatch):
    import importlib.util

    from gpiozero import Device

    if importlib.util.find_spec("lgpio") is not None:
        pytest.skip("lgpio is installed here, so the factory would load")
    # what the systemd unit sets; gpiozero raises ImportError for it instead of falling back
    monkeypatch.setenv("GPIOZERO_PIN_FACTORY", "lgpio")
    monkeypatch.setattr(Device, "pin_factory", None)
    panel = GpioButtonPanel()
    with pytest.raises(DeviceNotFound, match=r"'lgpio' cannot be loaded.*python3-lgpio"):
        await anext(aiter(panel))
    await panel.close()
