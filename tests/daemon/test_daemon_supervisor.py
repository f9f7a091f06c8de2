"""Supervisor: failures restart with capped backoff, kicks restart, stop cancels everything."""

from __future__ import annotations

import asyncio

import pytest

from uwbnav.daemon.supervisor import Supervisor, backoff_s


def test_backoff_doubles_and_caps():
    assert [backoff_s(n, 0.5, 4.0) for n in range(6)] == [0.5, 1.0, 2.0, 4.0, 4.0, 4.0]


async def test_a_failing_task_is_restarted_and_others_keep_running():
    events = []
    sup = Supervisor(backoff_initial_s=0.01, backoff_max_s=0.02, on_event=events.append)
    runs = {"bad": 0, "good": 0}

    async def bad():
        runs["bad"] += 1
        if runs["bad"] < 3:
            raise RuntimeError(f"boom {runs['bad']}")
        await asyncio.sleep(10)

    async def good():
        runs["good"] += 1
        await asyncio.sleep(10)

    sup.spawn("bad", bad)
    sup.spawn("good", good)
    for _ in range(100):
        await asyncio.sleep(0.01)
        if runs["bad"] >= 3:
            break
    assert runs["bad"] == 3
    assert runs["good"] == 1
    assert [e.kind for e in events] == ["failed", "failed"]
    assert events[0].detail == "RuntimeError: boom 1"
    assert events[1].restart_in_s == pytest.approx(0.02)  # second retry: doubled, capped
    assert sup.tasks["bad"].failures == 2
    assert sup.is_running("bad")
    await sup.stop(1.0)
    assert not sup.is_running("bad") and not sup.is_running("good")


async def test_kick_restarts_a_running_task():
    sup = Supervisor(backoff_initial_s=0.01)
    starts = []

    async def forever():
        starts.append(1)
        await asyncio.sleep(10)

    sup.spawn("src", forever, restart="always")
    await asyncio.sleep(0.01)
    assert sup.kick("src", "silent")
    for _ in range(50):
        await asyncio.sleep(0.01)
        if len(starts) == 2:
            break
    assert len(starts) == 2
    await sup.stop()


async def test_policies_for_a_task_that_returns():
    sup = Supervisor(backoff_initial_s=0.01)
    counts = {"once": 0, "always": 0}

    async def once():
        counts["once"] += 1

    async def always():
        counts["always"] += 1

    sup.spawn("once", once, restart="on-failure")
    sup.spawn("always", always, restart="always")
    await asyncio.sleep(0.1)
    assert counts["once"] == 1
    assert counts["always"] >= 2
    await sup.stop()


async def test_never_policy_gives_up_after_a_failure():
    events = []
    sup = Supervisor(backoff_initial_s=0.01, on_event=events.append)

    async def bad():
        raise OSError("gone")

    sup.spawn("x", bad, restart="never")
    await asyncio.sleep(0.05)
    assert [e.kind for e in events] == ["gave_up"]
    await sup.stop()


async def test_stop_cancels_every_task():
    sup = Supervisor()
    cancelled = []

    async def sleeper(i=0):
        try:
            await asyncio.sleep(100)
        except asyncio.CancelledError:
            cancelled.append(1)
            raise

    for i in range(5):
        sup.spawn(f"t{i}", sleeper)
    await asyncio.sleep(0.01)
    await sup.stop(1.0)
    assert len(cancelled) == 5
    assert not any(sup.is_running(f"t{i}") for i in range(5))


def test_bad_policy_and_duplicate_names_are_refused():
    async def main():
        sup = Supervisor()

        async def f():
            await asyncio.sleep(1)

        with pytest.raises(ValueError):
            sup.spawn("a", f, restart="sometimes")
        sup.spawn("a", f)
        with pytest.raises(ValueError):
            sup.spawn("a", f)
        await sup.stop()

    asyncio.run(main())


async def test_the_traceback_is_logged_once_per_failure_streak(caplog):
    sup = Supervisor(backoff_initial_s=0.001, backoff_max_s=0.002)
    runs = []

    async def unplugged():
        runs.append(1)
        raise OSError(2, "No such file or directory: '/dev/serial0'")

    sup.spawn("source:uwb", unplugged)
    for _ in range(200):
        await asyncio.sleep(0.005)
        if len(runs) >= 4:
            break
    await sup.stop(1.0)
    failed = [r for r in caplog.records if "task source:uwb failed" in r.getMessage()]
    assert all(r.levelname == "ERROR" for r in failed)  # one line per failure, not two
    assert len(failed) >= 4
    assert failed[0].exc_info is not None  # the first one shows where it came from
    assert all(r.exc_info is None for r in failed[1:])  # the rest: one line each
    assert all("/dev/serial0" in r.getMessage() for r in failed)


async def test_our_own_device_errors_need_no_traceback(caplog):
    from uwbnav.errors import DeviceNotFound

    sup = Supervisor(backoff_initial_s=0.001, backoff_max_s=0.002)

    async def no_bus():
        raise DeviceNotFound("I2C bus /dev/i2c-1 does not exist: enable I2C")

    sup.spawn("source:imu", no_bus)
    for _ in range(100):
        await asyncio.sleep(0.005)
        if sup.tasks["source:imu"].failures:
            break
    await sup.stop(1.0)
    failed = [r for r in caplog.records if "task source:imu failed" in r.getMessage()]
    assert failed and failed[0].exc_info is None
    assert "enable I2C" in failed[0].getMessage()
