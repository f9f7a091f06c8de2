"""The deviation → command table around the whole circle, thresholds and hysteresis."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uwbnav.frames import deviation_deg
from uwbnav.guidance import COMMANDS, GuidanceParams, classify

# The paper's Fig. 5 table: straight 15, rotate 120, no slight band; hysteresis 8.
P = GuidanceParams(straight_deg=15.0, slight_deg=0.0, rotate_deg=120.0, hysteresis_deg=8.0)
PAPER_COMMANDS = ("go_straight", "turn_left", "turn_right", "rotate_left", "rotate_right")
# a table with a slight band (straight 10, slight to 45, rotate beyond 95, hysteresis 4)
D = GuidanceParams(straight_deg=10.0, slight_deg=45.0, rotate_deg=95.0, hysteresis_deg=4.0)


@pytest.mark.parametrize(
    ("dev", "expected"),
    [
        (0.0, "go_straight"),
        (14.9, "go_straight"),
        (15.0, "go_straight"),  # exactly on the threshold: the milder command
        (15.01, "turn_right"),
        (-15.0, "go_straight"),
        (-15.01, "turn_left"),
        (90.0, "turn_right"),
        (-90.0, "turn_left"),
        (120.0, "turn_right"),  # exactly on the rotate threshold: still a turn
        (120.01, "rotate_right"),
        (-120.0, "turn_left"),
        (-120.01, "rotate_left"),
        (179.99, "rotate_right"),
        (180.0, "rotate_right"),  # ±180 with no history: (-180, 180] puts it on the right
        (-180.0, "rotate_right"),
        (-179.99, "rotate_left"),
        (360.0, "go_straight"),  # wraps
        (375.0, "go_straight"),
        (376.0, "turn_right"),
        (-345.0, "go_straight"),
        (-344.0, "turn_right"),
        (540.0, "rotate_right"),
        (200.0, "rotate_left"),  # = -160
        (250.0, "turn_left"),  # = -110
    ],
)
def test_table_without_history(dev, expected):
    assert classify(dev, None, P) == expected


def test_every_degree_around_the_circle():
    seen = []
    for d10 in range(-1800, 1801):
        d = d10 / 10
        c = classify(d, None, P)
        a = abs(((d + 180) % 360) - 180) if d != 180 else 180
        if a <= 15:
            assert c == "go_straight", d
        elif a <= 120:
            assert c in ("turn_left", "turn_right"), d
            assert (c == "turn_right") == (math.sin(math.radians(d)) > 0), d
        else:
            assert c in ("rotate_left", "rotate_right"), d
        seen.append(c)
    assert set(seen) == set(PAPER_COMMANDS)


@pytest.mark.parametrize(
    ("target", "heading", "expected"),
    [
        (5.0, 355.0, "go_straight"),  # wrap at 0/360: 10° to the right
        (355.0, 5.0, "go_straight"),
        (30.0, 350.0, "turn_right"),  # +40 across north
        (340.0, 20.0, "turn_left"),  # -40 across north
        (0.0, 180.0, "rotate_right"),  # exactly behind
        (90.0, 300.0, "rotate_right"),  # +150
        (300.0, 90.0, "rotate_left"),  # -150
    ],
)
def test_compass_wrap(target, heading, expected):
    assert classify(deviation_deg(target, heading), None, P) == expected


@pytest.mark.parametrize(
    ("prev", "dev", "expected"),
    [
        ("go_straight", 23.0, "go_straight"),  # inside straight band + hysteresis (closed)
        ("go_straight", 23.01, "turn_right"),
        ("go_straight", -23.0, "go_straight"),
        ("turn_right", 7.0, "turn_right"),
        ("turn_right", 6.99, "go_straight"),
        ("turn_right", 128.0, "turn_right"),
        ("turn_right", 128.01, "rotate_right"),
        ("rotate_right", 112.0, "rotate_right"),
        ("rotate_right", 111.99, "turn_right"),
        ("rotate_right", -175.0, "rotate_right"),  # across ±180 the rotate side is kept
        ("rotate_right", -172.0, "rotate_right"),
        ("rotate_right", -171.99, "rotate_left"),
        ("rotate_left", 180.0, "rotate_left"),
        ("rotate_left", 175.0, "rotate_left"),
        ("turn_right", -30.0, "turn_left"),  # the other side is never held by hysteresis
        ("turn_left", 30.0, "turn_right"),
        ("arrived", 30.0, "turn_right"),  # not a direction command: no hysteresis
    ],
)
def test_hysteresis_edges(prev, dev, expected):
    assert classify(dev, prev, P) == expected


@pytest.mark.parametrize("threshold", [15.0, -15.0, 120.0, -120.0, 180.0])
def test_jitter_on_a_threshold_does_not_flip_flop(threshold):
    prev = None
    commands = []
    for i in range(200):
        jitter = 5.0 * math.sin(i * 1.7)  # ±5° of IMU noise, less than the 8° hysteresis
        prev = classify(threshold + jitter, prev, P)
        commands.append(prev)
    changes = sum(a != b for a, b in itertools.pairwise(commands))
    assert changes <= 1, commands


def test_without_hysteresis_the_same_jitter_flips():
    p0 = GuidanceParams(straight_deg=15.0, slight_deg=0.0, rotate_deg=120.0, hysteresis_deg=0.0)
    prev, changes = None, 0
    for i in range(200):
        c = classify(15.0 + 5.0 * math.sin(i * 1.7), prev, p0)
        changes += prev is not None and c != prev
        prev = c
    assert changes > 10


def test_non_finite_deviation_is_refused():
    with pytest.raises(ValueError, match="finite"):
        classify(math.nan, None, P)
    with pytest.raises(ValueError):
        classify(math.inf, "go_straight", P)


@given(st.floats(-720, 720), st.sampled_from([None, *PAPER_COMMANDS]))
def test_result_is_always_a_command_and_side_is_right(dev, prev):
    c = classify(dev, prev, P)
    assert c in PAPER_COMMANDS
    w = deviation_deg(dev, 0.0)
    if abs(w) < P.straight_deg - P.hysteresis_deg:
        assert c == "go_straight"
    if P.straight_deg + P.hysteresis_deg < abs(w) < 170.0:
        # far from straight and from ±180, the side always matches the sign
        assert (c in ("turn_right", "rotate_right")) == (w > 0)


@given(st.floats(-180, 180))
def test_hysteresis_is_idempotent(dev):
    c = classify(dev, None, P)
    assert classify(dev, c, P) == c


@pytest.mark.parametrize(
    ("dev", "expected"),
    [
        (0.0, "go_straight"),
        (10.0, "go_straight"),
        (10.01, "slight_right"),
        (-30.0, "slight_left"),
        (45.0, "slight_right"),
        (45.01, "turn_right"),
        (-95.0, "turn_left"),
        (-95.01, "rotate_left"),
        (180.0, "rotate_right"),
    ],
)
def test_default_table_has_a_slight_band(dev, expected):
    assert classify(dev, None, D) == expected


@pytest.mark.parametrize(
    ("prev", "dev", "expected"),
    [
        ("go_straight", 14.0, "go_straight"),  # 10 + 4 hysteresis
        ("go_straight", 14.01, "slight_right"),
        ("slight_right", 6.0, "slight_right"),
        ("slight_right", 5.99, "go_straight"),
        ("slight_right", 49.0, "slight_right"),
        ("slight_right", 49.01, "turn_right"),
        ("turn_right", 41.0, "turn_right"),
        ("turn_right", 40.99, "slight_right"),
        ("slight_left", 20.0, "slight_right"),  # the other side is never held
    ],
)
def test_slight_band_hysteresis(prev, dev, expected):
    assert classify(dev, prev, D) == expected


@given(st.floats(-720, 720), st.sampled_from([None, *COMMANDS]))
def test_default_result_side_is_right(dev, prev):
    c = classify(dev, prev, D)
    assert c in COMMANDS
    w = deviation_deg(dev, 0.0)
    if D.straight_deg + D.hysteresis_deg < abs(w) < 170.0:
        assert c.endswith("right") == (w > 0)


def test_slight_band_must_sit_between_straight_and_rotate():
    from uwbnav.errors import ConfigError

    with pytest.raises(ConfigError, match="slight_deg"):
        GuidanceParams(slight_deg=12.0)  # inside the straight band (15)
    with pytest.raises(ConfigError, match="slight_deg"):
        GuidanceParams(slight_deg=108.0)  # within hysteresis of rotate (110 − 5)
    assert GuidanceParams(slight_deg=0.0).slight_deg == 0.0
