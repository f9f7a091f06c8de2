"""The family of simulated people: each trait of the presets does what docs/simulation.md says."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from uwbnav.errors import ConfigError
from uwbnav.records import Say
from uwbnav.sim.person import PERSON_NAMES, PERSONS, person
from uwbnav.sim.walker import Walker, WalkerParams

QUIET = WalkerParams(wobble_deg=0.0, reaction_min_s=1.0, reaction_max_s=1.0, reaction_jitter_s=0.0)


def walker(params: WalkerParams = QUIET, seed: int = 1, bearing: float = 0.0, speed: float = 1.0) -> Walker:
    return Walker(0.0, 0.0, bearing, params, np.random.default_rng(seed), speed_mps=speed)


def run(w: Walker, t0: float, t1: float) -> float:
    t = t0
    while t < t1 - 1e-9:
        t = round(t + 0.02, 6)
        w.step(t, 0.02)
    return t


def test_presets_by_name() -> None:
    assert set(PERSON_NAMES) >= {"default", "stress"}
    assert person("default") == WalkerParams()
    with pytest.raises(ConfigError, match="stress"):
        person("nobody")


def test_stress_ranges_are_the_documented_ones() -> None:
    s = PERSONS["stress"]
    assert (s.reaction_min_s, s.reaction_max_s) == (0.5, 2.0)
    assert (s.turn_min_deg, s.turn_max_deg) == (40.0, 110.0)
    assert (s.slight_min_deg, s.slight_max_deg) == (5.0, 35.0)
    assert (s.speed_min_mps, s.speed_max_mps) == (0.3, 1.2)
    assert s.veer_max_dps == 3.0 and s.miss_p == 0.03 and s.mirror_p == 0.02
    assert s.stop_reaction_factor < 1.0 and 0.0 < s.stop_min_s <= s.stop_max_s


def test_veering_drifts_a_straight_walk_by_a_personal_constant_rate() -> None:
    w = walker(replace(QUIET, veer_max_dps=3.0), seed=3)
    assert 0.0 < abs(w.veer_dps) <= 3.0
    w.hear(Say(0.0, "go_straight", "Go straight."))
    run(w, 0.0, 6.0)
    assert w.bearing_deg == pytest.approx((w.veer_dps * 5.0) % 360.0, abs=0.5)  # walking from 1.0 s


def test_a_stop_is_reacted_to_faster_than_a_turn() -> None:
    p = replace(QUIET, stop_reaction_factor=0.5)
    w = walker(p)
    w.hear(Say(0.0, "turn_left", "Turn left."))
    w.hear(Say(5.0, "stop", "Stop."))
    w.hear(Say(10.0, "stop_turning", "", tone="confirm"))  # the chime is a simple reaction too
    t_act = [h.t_act - h.t_heard for h in w.queue]
    assert t_act == pytest.approx([1.0, 0.5, 0.5])


def test_stopping_takes_time_while_walking() -> None:
    w = walker(replace(QUIET, stop_min_s=0.4, stop_max_s=0.4))
    w.hear(Say(0.0, "go_straight", "Go straight."))
    run(w, 0.0, 3.0)
    y_said = w.y_m
    w.hear(Say(3.0, "stop", "Stop."))
    run(w, 3.0, 6.0)
    # a reaction delay at full pace, then ~half the stopping time's worth of slowing down
    assert w.y_m - y_said == pytest.approx(1.0 + 0.2, abs=0.05)
    assert w.mode == "stopped"


def test_turns_are_read_loosely_within_their_ranges() -> None:
    amounts = []
    for seed in range(40):
        w = walker(replace(QUIET, turn_min_deg=40.0, turn_max_deg=110.0), seed=seed, speed=0.0)
        w.hear(Say(0.0, "turn_right", "Turn right."))
        run(w, 0.0, 5.0)
        amounts.append(w.bearing_deg)
    assert min(amounts) >= 40.0 - 1e-6 and max(amounts) <= 110.0 + 1e-6
    assert max(amounts) - min(amounts) > 40.0  # not one fixed amount


def test_some_prompts_are_not_taken_in_and_some_are_carried_out_the_wrong_way() -> None:
    p = replace(QUIET, miss_p=0.03, mirror_p=0.02)
    missed = mirrored = 0
    for seed in range(60):
        w = walker(p, seed=seed)
        for i in range(50):
            w.hear(Say(float(i), "turn_left", "Turn left."))
        missed += len(w.missed)
        mirrored += w.mirrored
    n = 60 * 50
    assert 0.015 * n < missed < 0.05 * n
    assert 0.008 * n < mirrored < 0.035 * n
    # only left/right prompts are mirrored
    w = walker(replace(QUIET, mirror_p=0.5), seed=5)
    for i in range(20):
        w.hear(Say(float(i), "go_straight", "Go straight."))
    assert w.mirrored == 0 and all(h.command == "go_straight" for h in w.queue)


def test_the_default_person_has_none_of_the_stress_traits() -> None:
    w = walker(WalkerParams(), seed=9)
    assert w.veer_dps == 0.0 and w.stop_s == 0.0
    for i in range(200):
        w.hear(Say(float(i), "turn_left", "Turn left."))
    assert not w.missed and w.mirrored == 0


def test_the_quarter_and_slow_people_differ_from_default_only_where_documented() -> None:
    d, q, s = WalkerParams(), PERSONS["quarter"], PERSONS["slow"]
    assert (q.rotate_min_deg, q.rotate_max_deg) == (80.0, 100.0)
    assert replace(q, rotate_min_deg=d.rotate_min_deg, rotate_max_deg=d.rotate_max_deg) == d
    assert (s.reaction_min_s, s.reaction_max_s) == (1.2, 2.0)
    assert (s.speed_min_mps, s.speed_max_mps) == (0.3, 0.8)
    assert replace(s, reaction_min_s=0.5, reaction_max_s=1.5, speed_min_mps=0.4, speed_max_mps=1.0) == d


def test_a_quarter_person_turns_a_quarter_for_rotate_and_waits() -> None:
    w = walker(replace(PERSONS["quarter"], wobble_deg=0.0, reaction_jitter_s=0.0), seed=2)
    w.hear(Say(0.0, "rotate_right", "Rotate right."))
    run(w, 0.0, 4.5)
    assert 80.0 <= w.bearing_deg <= 100.0
    assert w.mode == "waiting" and w.walked_m == 0.0


def test_every_preset_is_a_choice_of_the_config_key_and_the_cli() -> None:
    from uwbnav.daemon.config import SCHEMA

    key = next(k for k in SCHEMA["sim"] if k.name == "person")
    assert tuple(key.choices) == PERSON_NAMES
    from uwbnav.cli.simulate import _person_choices

    assert _person_choices() == PERSON_NAMES
