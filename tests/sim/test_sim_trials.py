"""Trips through the real daemon core: determinism, outcomes, batches, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from uwbnav.sim.batch import run_batch, trial_specs
from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

LAB = str(bundled_map("lab"))


def test_same_seed_same_trip() -> None:
    a = run_trial(TrialSpec(1, LAB))
    b = run_trial(TrialSpec(1, LAB))
    assert a.summary() == b.summary()
    assert [(s.t, s.command) for s in a.says] == [(s.t, s.command) for s in b.says]
    assert a.track == b.track
    c = run_trial(TrialSpec(2, LAB))
    assert c.summary() != a.summary()


def test_a_trip_is_guided_by_the_daemon_and_ends_sensibly() -> None:
    r = run_trial(TrialSpec(1, LAB))
    assert r.outcome in ("arrived", "collision", "timeout", "arrived_far", "no_route")
    assert r.says and all(isinstance(s.command, str) for s in r.says)
    assert r.says[0].t >= 2.0, "nothing is said before the start button"
    assert r.routes and r.routes[0].reason == "initial"
    assert r.optimal_m > 0 and r.walked_m >= 0
    assert r.fixes, "the positioner produced fixes from the simulated ranges"
    # Estimated positions follow the true ones (the radio is calibrated to ~0.1-0.2 m).
    errs = [
        ((s.est_xy[0] - s.true_xy[0]) ** 2 + (s.est_xy[1] - s.true_xy[1]) ** 2) ** 0.5
        for s in r.says
        if s.est_xy
    ]
    assert errs and sorted(errs)[len(errs) // 2] < 0.6
    if r.success:
        assert r.says[-1].command == "arrived"
        assert r.arrival_error_m is not None


def test_the_walker_hears_exactly_what_the_daemon_says() -> None:
    r = run_trial(TrialSpec(3, LAB))
    assert all(isinstance(s.text, str) and s.text for s in r.says)
    directional = {"go_straight", "turn_left", "turn_right", "rotate_left", "rotate_right"}
    assert directional & {s.command for s in r.says}, "guidance gave at least one directional prompt"
    # the walker hears only through the speaker's channel: at most what was said, each when said
    assert 0 < r.heard <= len(r.says)


def test_batch_specs_are_seeded_and_split_the_rearranged_modes() -> None:
    specs = trial_specs("rearranged", 4, 5, LAB)
    assert [s.map_update for s in specs] == ["before", "during", "before", "during"]
    assert len({s.seed for s in specs}) == 4
    assert trial_specs("rearranged", 4, 5, LAB)[2].seed == specs[2].seed
    with pytest.raises(ValueError):
        trial_specs("sideways", 1, 0, LAB)


@pytest.mark.slow
def test_short_static_batch_summary() -> None:
    s = run_batch("static", 6, seed=0, map_path=LAB, workers=1)
    d = s.to_dict()
    assert d["trials"] == 6
    assert d["successes"] == sum(r.success for r in s.results)
    assert 0.0 <= d["success_rate"] <= 1.0
    assert d["collisions"] == sum(r.collision for r in s.results)
    assert sum(d["outcomes"].values()) == 6
    ok = [r for r in s.results if r.success]
    assert ok, "at least one trip of six arrives"
    assert all(0.5 < r.path_ratio < 3.0 for r in ok)


@pytest.mark.slow
@pytest.mark.parametrize(("who", "least_ok", "most_collisions"), [("default", 6, 2), ("stress", 5, 2)])
def test_short_static_batch_per_person(who: str, least_ok: int, most_collisions: int) -> None:
    """A regression alarm per person preset, with speech taking its time (not the target).

    12 trips of batch seed 0 on the lab arrive 8 (default) and 7 (stress) times today, with 2
    and 0 collisions; 200-trip figures and the targets they fall short of are in
    docs/simulation.md. The floors leave slack for changes that reshuffle the random draws.
    """
    s = run_batch("static", 12, seed=0, map_path=LAB, workers=2, person=who)
    outcomes = [r.outcome for r in s.results]
    assert s.successes >= least_ok, outcomes
    assert sum(r.collision for r in s.results) <= most_collisions, outcomes
    ok = [r for r in s.results if r.success]
    assert all(r.path_ratio <= 3.0 for r in ok)
    # every phrase the walker acted on was heard to its end, after it was decided
    for r in s.results:
        assert r.heard <= len(r.says)


@pytest.mark.slow
def test_rearranged_trial_changes_the_map_during_the_trip() -> None:
    r = run_trial(TrialSpec(11, LAB, "rearranged", "during"))
    assert r.world is not None and r.map_occ is not None
    assert (r.world.blocked != r.map_occ.blocked).any(), "the furniture moved"
    if r.outcome not in ("collision",) and r.walked_m > 0.35 * r.optimal_m + 1.0:
        assert r.map_changed_t is not None, "the map watcher picked the new file up"
    before = run_trial(TrialSpec(10, LAB, "rearranged", "before"))
    assert before.map_occ is not None and before.world is not None
    assert (before.world.blocked == before.map_occ.blocked).all(), "the daemon started on the new map"


def test_cli_simulate_json_and_table2() -> None:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "uwbnav",
            "simulate",
            "--trials",
            "2",
            "--seed",
            "3",
            "--json",
            "--workers",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for key in ("trials", "successes", "success_rate", "collisions", "mean_time_s", "path_ratio"):
        assert key in d
    assert d["trials"] == 2
    # the positioning of the batch (issue 13's check): every fix scored, none in a wall
    pq = d["positioning"]
    assert pq["valid_fixes"] > 100 and 0.9 <= pq["coverage"] <= 1.0
    assert 0.0 < pq["error_p90_m"] <= pq["error_max_m"] < 1.5
    assert pq["in_wall"] == 0
    out = subprocess.run(
        [sys.executable, "-m", "uwbnav", "simulate", "--table2"], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert "P1" in out.stdout and "avg" in out.stdout


def test_cli_simulate_bad_input_exits_2() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "uwbnav", "simulate", "--trials", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and "trials" in out.stderr
    out = subprocess.run(
        [sys.executable, "-m", "uwbnav", "simulate", "--map", "nowhere"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and "nowhere" in out.stderr


def test_cli_demo_prints_instructions() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "uwbnav", "demo"], capture_output=True, text=True, timeout=120
    )
    assert out.returncode in (0, 1), out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("Simulated trip in")
    assert any(" s  (" in ln for ln in lines[1:])


def test_demo_shows_the_route_distance_as_the_voice_says_it(capsys) -> None:
    import re

    from uwbnav.cli.main import main

    # the notice is said only where it cannot hold up a direction cue: not on every trip, so
    # the first demo seed whose trip says it is the one checked
    for seed in range(12):
        main(["demo", "--seed", str(seed)])
        lines = capsys.readouterr().out.splitlines()
        shown = re.search(r'route: "([\d.]+) metres" as spoken \(([\d.]+) m planned', lines[1])
        assert shown, lines[1]
        assert lines[2].startswith("  shortest walk from the true start")
        spoken = [re.search(r"Going to .*, ([\d.]+) metres\.", ln) for ln in lines]
        spoken = [m.group(1) for m in spoken if m]
        if spoken:
            assert spoken[0] == shown.group(1)
            return
    raise AssertionError("no demo trip of seeds 0-11 said where it was going")


def test_demo_marks_earcons_so_no_phrase_reads_twice() -> None:
    from uwbnav.cli.demo import _shown

    # the arrival earcon is followed by the words: the printout must not read "Arrived" twice
    assert _shown("Arrived at goal: the door.", "arrived") == "(arrival tone)"
    assert _shown("Stop.", "alert") == "Stop. (alert: three beeps)"
    assert _shown("Go straight.", None) == "Go straight."


def test_route_lines_round_like_speech() -> None:
    from types import SimpleNamespace

    from uwbnav.cli.demo import route_lines
    from uwbnav.guidance import spoken_distance_m
    from uwbnav.guidance.catalog import format_number

    def shown(length_m: float) -> str:
        r = SimpleNamespace(optimal_m=1.0, routes=[SimpleNamespace(length_m=length_m)])
        return route_lines(r)[0].split('"')[1]

    for x in (0.2, 1.3, 2.74, 2.76, 3.4, 4.57, 12.5):  # the guide's own rounding, whatever it is
        assert shown(x) == f"{format_number(spoken_distance_m(x))} metres"
    assert route_lines(SimpleNamespace(optimal_m=1.0, routes=[]))[0] == "route: none planned"


def test_during_trial_starting_next_to_moved_furniture_learns_of_it_as_the_trip_starts() -> None:
    # trial 1000078 starts within the notice distance of a cell the rearrangement changed: no
    # change made once the walker sets off could come in time, so the map file is written while
    # they wait and the watcher's reload lands as the trip begins (SETTLE_S = 2 s)
    from uwbnav.sim.trip import SETTLE_S

    r = run_trial(TrialSpec(1000078, LAB, "rearranged", "during"))
    assert r.map_changed_t is not None
    assert SETTLE_S <= r.map_changed_t <= SETTLE_S + 0.5
    assert not r.collision
