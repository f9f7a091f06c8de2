"""StandPoint: the mean of a standing user's fixes."""

from __future__ import annotations

import random

import pytest

from uwbnav.guidance.stand_point import StandPoint


def test_mean_of_standing_fixes_is_steadier_than_one_fix():
    rng = random.Random(3)
    sp = StandPoint()
    for i in range(30):
        sp.add(i * 0.1, 2.0 + rng.gauss(0.0, 0.08), 3.0 + rng.gauss(0.0, 0.08))
    x, y = sp.xy
    assert sp.count == 30
    assert abs(x - 2.0) < 0.05 and abs(y - 3.0) < 0.05


def test_a_fix_far_from_the_mean_restarts_it():
    sp = StandPoint(jump_m=0.3)
    for i in range(10):
        sp.add(i * 0.1, 1.0, 1.0)
    sp.add(1.0, 1.5, 1.0)  # the user walked after all
    assert sp.count == 1 and sp.xy == pytest.approx((1.5, 1.0))


def test_only_the_window_counts_and_reset_forgets():
    sp = StandPoint(window_s=1.0)
    sp.add(0.0, 0.0, 0.0)
    for i in range(1, 21):
        sp.add(i * 0.1, 0.2, 0.0)
    assert sp.xy == pytest.approx((0.2, 0.0))  # the first fix fell out of the last second
    sp.reset()
    assert sp.xy is None and sp.count == 0
