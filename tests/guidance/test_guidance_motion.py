"""Motion: speed from the fixes, and walking told apart from a standing user's fix scatter."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from uwbnav.guidance.motion import SPEED_FIT_S, Motion


def _walk(
    motion: Motion, rng: random.Random, *, speed_mps: float, sigma_m: float, seconds: float
) -> list[float]:
    """Fixes at 8 Hz of a walk north at ``speed_mps`` with ``sigma_m`` of scatter; the speeds read."""
    motion.on_heading(0.0, 0.0)
    reads = []
    for i in range(int(seconds * 8)):
        t = i / 8
        motion.on_heading(t, 0.0)
        motion.on_fix(
            t, 5.0 + rng.gauss(0.0, sigma_m), 1.0 + speed_mps * t + rng.gauss(0.0, sigma_m), sigma_m
        )
        if t >= 1.5:
            reads.append(motion.speed_mps)
    return reads


def test_speed_of_a_walk_through_scattered_fixes_is_near_the_true_speed():
    # a building's fixes scatter by ~0.15 m: the speed read must not grow with the scatter (the
    # stop distance is that speed times the time a "Stop." takes)
    reads = _walk(Motion(), random.Random(7), speed_mps=0.9, sigma_m=0.15, seconds=20.0)
    assert statistics.median(reads) == pytest.approx(0.9, abs=0.1)
    assert statistics.quantiles(reads, n=10)[-1] < 1.25


def test_speed_in_a_clean_room_follows_the_walk():
    reads = _walk(Motion(), random.Random(3), speed_mps=0.5, sigma_m=0.03, seconds=10.0)
    assert statistics.median(reads) == pytest.approx(0.5, abs=0.03)


def test_a_standing_user_is_not_read_as_walking():
    rng = random.Random(11)
    m = Motion()
    walking = 0
    for i in range(160):
        t = i / 8
        m.on_heading(t, 90.0)
        m.on_fix(t, 2.0 + rng.gauss(0.0, 0.08), 3.0 + rng.gauss(0.0, 0.08), 0.08)
        walking += m.walking
    assert walking == 0
    assert m.speed_mps < 0.28


def test_no_speed_until_the_fixes_span_enough_time():
    m = Motion()
    m.on_fix(0.0, 0.0, 0.0)
    m.on_fix(0.1, 0.0, 0.1)
    assert m.speed_mps == 0.0  # two fixes: no fit
    m.on_fix(0.2, 0.0, 0.2)
    assert m.speed_mps == 0.0  # three, but 0.2 s apart: too short a span to trust
    m.on_fix(0.4, 0.0, 0.4)
    assert m.speed_mps == pytest.approx(1.0)


def test_only_the_last_second_counts():
    m = Motion()
    # a fast second, then standing still for longer than the fit window
    for i in range(9):
        m.on_fix(i / 8, 0.0, 1.5 * i / 8)
    t0 = 8 / 8
    for i in range(1, int(SPEED_FIT_S * 8) + 4):
        m.on_fix(t0 + i / 8, 0.0, 1.5)
    assert m.speed_mps == pytest.approx(0.0, abs=1e-9)
    assert math.isfinite(m.speed_mps)


def _scatter_like_a_walk(m: Motion, feet: str | None) -> None:
    """A standing wearer's fixes (0.15 m error) drifting 0.3 m ahead within a second: scatter."""
    for i in range(10):
        t = i / 8
        m.on_heading(t, 0.0)
        if feet is not None:
            m.on_feet(t, feet)
        m.on_fix(t, 1.0, 2.0 + 0.035 * i, 0.15)


def test_a_still_head_vetoes_a_walk_the_fixes_only_may_be():
    # in a building a standing wearer's fixes drift like a walk every few seconds; the helmet's
    # IMU feels no steps, so that is no walk for the look-ahead's alert
    m = Motion()
    _scatter_like_a_walk(m, None)
    assert m.may_walk_into_danger and not m.walking  # without the IMU: may be a walk, for safety
    m = Motion()
    _scatter_like_a_walk(m, "standing")
    assert not m.may_walk_into_danger
    # arrival and the watch after it still count it as a walk: the IMU sees a set-off late
    assert m.maybe_walking
    for feet in ("walking", "unknown"):
        m = Motion()
        _scatter_like_a_walk(m, feet)
        assert m.may_walk_into_danger


def test_a_stale_imu_state_vetoes_nothing():
    m = Motion()
    m.on_feet(0.0, "standing")  # the IMU then went quiet
    for i in range(10):
        t = 1.0 + i / 8
        m.on_heading(t, 0.0)
        m.on_fix(t, 1.0, 2.0 + 0.035 * i, 0.15)
    assert m.may_walk_into_danger


def test_a_move_beyond_the_scatter_is_a_walk_whatever_the_imu_says():
    m = Motion()
    for i in range(12):
        t = i / 8
        m.on_heading(t, 0.0)
        m.on_feet(t, "standing")
        m.on_fix(t, 1.0, 2.0 + 0.1 * i, 0.05)  # 0.8 m/s, 1.1 m in 1.4 s: clean fixes
    assert m.walking and m.may_walk_into_danger
