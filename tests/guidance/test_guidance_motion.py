"""Motion: walking read from fixes, vetoed by the helmet's stand/walk belief."""

from __future__ import annotations

import numpy as np

from uwbnav.guidance.motion import Motion


def _scatter(m: Motion, gait_p: float | None, *, gait_lag_s: float = 0.0, seed: int = 3) -> list[bool]:
    """A person standing at (0, 0) facing north, fixes scattered 0.3 m (walls between tag and
    anchors), at 10 Hz for 4 s; what ``maybe_walking`` said after each fix."""
    rng = np.random.default_rng(seed)
    said = []
    for i in range(40):
        t = 0.1 * i
        m.on_heading(t, 0.0)
        if gait_p is not None:
            m.on_gait(t - gait_lag_s, gait_p)
        x, y = 0.3 * rng.standard_normal(2)
        m.on_fix(t, float(x), float(y), 0.05)
        said.append(m.maybe_walking or m.walking)
    return said


def test_scattered_fixes_of_a_standing_person_read_as_walking_without_the_imu():
    assert any(_scatter(Motion(), None))


def test_feet_the_helmet_feels_still_are_not_walking_whatever_the_fixes_say():
    m = Motion()
    assert not any(_scatter(m, 0.05))
    assert m.feet_still


def test_the_imu_belief_only_vetoes_when_it_says_still_and_is_fresh():
    assert any(_scatter(Motion(), 0.5))  # undecided: the fixes decide, as without it
    assert any(_scatter(Motion(), 0.05, gait_lag_s=2.0))  # two seconds old: not used


def test_a_walk_is_read_from_the_fixes_when_the_helmet_feels_steps():
    m = Motion()
    for i in range(30):
        t = 0.1 * i
        m.on_heading(t, 0.0)
        m.on_gait(t, 0.95)
        m.on_fix(t, 0.0, 0.8 * t, 0.05)
    assert m.walking and m.maybe_walking


def test_a_nan_belief_is_no_belief():
    m = Motion()
    m.on_gait(0.0, float("nan"))
    assert m.gait_p is None and not m.feet_still
