"""The simulated person obeys each spoken command, after a reaction delay, at finite rates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwbnav.frames import wrap180
from uwbnav.records import Say
from uwbnav.sim.walker import Walker, WalkerParams

CALM = WalkerParams(wobble_deg=0.0)


def _walker(bearing: float = 0.0, params: WalkerParams = CALM, speed: float = 0.8) -> Walker:
    return Walker(1.0, 1.0, bearing, params, np.random.default_rng(1), speed_mps=speed)


def _run(w: Walker, t0: float, t1: float, dt: float = 0.02) -> float:
    t = t0
    while t < t1 - 1e-9:
        t += dt
        w.step(t, dt)
    return t


def test_standing_walker_does_not_move_until_told() -> None:
    w = _walker()
    _run(w, 0.0, 3.0)
    assert (w.x_m, w.y_m) == (1.0, 1.0)
    assert w.walked_m == 0.0


def test_go_straight_walks_ahead_after_the_reaction_delay() -> None:
    w = _walker(bearing=90.0)  # facing map +x
    w.hear(Say(0.0, "go_straight", "Go straight"))
    _run(w, 0.0, 0.45)
    assert w.walked_m == 0.0, "nobody reacts within 0.45 s"
    _run(w, 0.45, 4.0)
    assert w.x_m > 2.5 and abs(w.y_m - 1.0) < 1e-6
    assert w.walked_m == pytest.approx(w.x_m - 1.0)
    assert 0.8 * 2.5 <= w.walked_m <= 0.8 * 3.5 + 1e-6


@pytest.mark.parametrize(("command", "sign"), [("turn_left", -1), ("turn_right", 1)])
def test_turn_commands_turn_that_way_while_walking(command: str, sign: int) -> None:
    w = _walker(bearing=0.0)
    w.hear(Say(0.0, "go_straight", ""))
    _run(w, 0.0, 2.0)
    w.hear(Say(2.0, command, ""))
    _run(w, 2.0, 6.0)
    turned = wrap180(w.bearing_deg - 0.0)
    assert sign * turned >= CALM.turn_min_deg - 1e-6
    assert sign * turned <= CALM.turn_max_deg + 1e-6
    assert w.mode == "walking", "after the turn the person walks on"


def test_a_standing_walker_told_to_turn_turns_on_the_spot_then_sets_off() -> None:
    w = _walker(bearing=0.0)
    w.hear(Say(0.0, "turn_left", ""))
    _run(w, 0.0, 1.4)
    assert (w.x_m, w.y_m) == (1.0, 1.0) and w.mode == "rotating"
    _run(w, 1.4, 5.0)
    assert w.mode == "walking" and w.walked_m > 0


def test_go_straight_ends_a_turn_early_with_overshoot_from_the_delay() -> None:
    p = WalkerParams(
        wobble_deg=0.0, turn_min_deg=90.0, turn_max_deg=90.0, reaction_min_s=1.0, reaction_max_s=1.0
    )
    w = _walker(params=p)
    w.hear(Say(0.0, "go_straight", ""))
    _run(w, 0.0, 2.0)
    w.hear(Say(2.0, "turn_right", ""))
    _run(w, 2.0, 3.2)  # turning (while walking) since t = 3.0
    w.hear(Say(3.2, "go_straight", ""))
    _run(w, 3.2, 6.0)
    turned = wrap180(w.bearing_deg)
    # turned from 3.0 s until 4.2 s at 45°/s: 54°, not the full 90°
    assert turned == pytest.approx(p.turn_rate_deg_s * 1.2, abs=2.0)


@pytest.mark.parametrize(("command", "sign"), [("rotate_left", -1), ("rotate_right", 1)])
def test_rotate_turns_on_the_spot(command: str, sign: int) -> None:
    w = _walker(bearing=45.0)
    w.hear(Say(0.0, command, ""))
    _run(w, 0.0, 4.0)
    assert (w.x_m, w.y_m) == (1.0, 1.0), "rotating is on the spot"
    turned = sign * wrap180(w.bearing_deg - 45.0)
    assert turned >= CALM.rotate_min_deg - 1e-6 or turned <= -(360 - CALM.rotate_max_deg) + 1e-6
    assert w.mode == "waiting"
    _run(w, 4.0, 4.0 + CALM.patience_s + 0.1)
    assert w.mode == "walking", "after waiting in silence the person walks on"


@pytest.mark.parametrize("command", ["position_lost", "stop"])
def test_stop_commands_stop_the_walker_until_the_next_instruction(command: str) -> None:
    w = _walker()
    w.hear(Say(0.0, "go_straight", ""))
    _run(w, 0.0, 3.0)
    w.hear(Say(3.0, command, ""))
    _run(w, 3.0, 5.0)
    y_stopped = w.y_m
    _run(w, 5.0, 8.0)
    assert w.y_m == y_stopped and not w.moving
    w.hear(Say(8.0, "go_straight", ""))
    _run(w, 8.0, 11.0)
    assert w.y_m > y_stopped


def test_arrived_ends_the_trip_and_later_commands_are_ignored() -> None:
    w = _walker()
    w.hear(Say(0.0, "go_straight", ""))
    _run(w, 0.0, 2.0)
    w.hear(Say(2.0, "arrived", "Arrived at goal"))
    _run(w, 2.0, 4.0)
    assert w.done
    pos = w.xy
    w.hear(Say(4.0, "go_straight", ""))
    _run(w, 4.0, 7.0)
    assert w.xy == pos


def test_information_does_not_change_motion() -> None:
    w = _walker()
    w.hear(Say(0.0, "route_changed", "Route changed"))
    _run(w, 0.0, 3.0)
    assert w.mode == "standing"


def test_commands_are_acted_on_in_order_heard() -> None:
    w = _walker()
    w.hear(Say(0.0, "turn_left", ""))
    w.hear(Say(0.1, "go_straight", ""))
    assert [h.command for h in w.queue] == ["turn_left", "go_straight"]
    assert w.queue[0].t_act <= w.queue[1].t_act


def test_speed_and_wobble_stay_within_the_model() -> None:
    p = WalkerParams()
    speeds = [Walker(0, 0, 0, p, np.random.default_rng(s)).speed_mps for s in range(200)]
    assert min(speeds) >= p.speed_min_mps and max(speeds) <= p.speed_max_mps
    w = Walker(0.0, 0.0, 0.0, p, np.random.default_rng(3), speed_mps=1.0)
    w.hear(Say(0.0, "go_straight", ""))
    wob = []
    t = 0.0
    while t < 120.0:
        t += 0.02
        w.step(t, 0.02)
        wob.append(w.wobble)
    rms = math.sqrt(float(np.mean(np.square(wob[500:]))))
    assert 0.5 * p.wobble_deg < rms < 1.6 * p.wobble_deg


def _delays(params: WalkerParams, seed: int, n: int = 40) -> list[float]:
    w = Walker(1.0, 1.0, 0.0, params, np.random.default_rng(seed))
    for i in range(n):
        w.hear(Say(10.0 * i, "go_straight", ""))
    return [h.t_act - h.t_heard for h in w.queue]


def test_reaction_time_is_a_personal_trait_with_small_jitter() -> None:
    p = WalkerParams()
    spans, bases = [], []
    for seed in range(12):
        d = _delays(p, seed)
        assert all(p.reaction_min_s - 1e-9 <= x <= p.reaction_max_s + 1e-9 for x in d)
        spans.append(max(d) - min(d))
        bases.append(sum(d) / len(d))
    assert max(spans) <= 2 * p.reaction_jitter_s + 1e-9, "one person's delays stay close together"
    assert max(bases) - min(bases) > 0.5, "different people react at different speeds"


def test_a_jitter_as_wide_as_the_range_gives_independent_delays_per_command() -> None:
    p = WalkerParams(reaction_jitter_s=1.0)
    d = _delays(p, 3, 200)
    assert min(d) < 0.6 and max(d) > 1.4
    assert all(0.5 - 1e-9 <= x <= 1.5 + 1e-9 for x in d)
