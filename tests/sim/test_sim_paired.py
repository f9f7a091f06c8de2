"""Two batches of the same trips compared trip by trip (``uwbnav simulate --baseline``)."""

from __future__ import annotations

import json
import math

import pytest

from uwbnav.errors import ConfigError
from uwbnav.sim.batch import SEED_STRIDE
from uwbnav.sim.paired import compare, describe, exact_mcnemar_p, load_baseline


def _summary(failed, trials=100, seed=0, collisions=None, **over):
    first = seed * SEED_STRIDE
    d = {
        "scenario": "static",
        "seed": seed,
        "person": "default",
        "map": "lab",
        "trials": trials,
        "failed_seeds": [first + i for i in failed],
    }
    if collisions is not None:
        d["collision_seeds"] = [first + i for i in collisions]
    d.update(over)
    return d


def test_the_exact_test_of_a_split_of_changed_trips():
    assert exact_mcnemar_p(0, 0) == 1.0
    # 7 against 13: P(X <= 7 | n = 20, 1/2) = 0.1316, two-sided 0.2632
    assert exact_mcnemar_p(7, 13) == pytest.approx(0.2632, abs=1e-4)
    assert exact_mcnemar_p(13, 7) == exact_mcnemar_p(7, 13)
    assert exact_mcnemar_p(10, 10) == 1.0  # capped: the two tails overlap
    assert exact_mcnemar_p(2, 33) < 1e-6
    assert exact_mcnemar_p(0, 6) == pytest.approx(2 / 64)


def test_only_the_trips_that_changed_count():
    base = _summary(failed=[1, 2, 3, 4], collisions=[4])
    now = _summary(failed=[3, 4, 5], collisions=[5])
    p = compare(base, now, where="old.json")
    assert p["trials"] == 100
    assert p["baseline_success_rate"] == 0.96 and p["success_rate"] == 0.97
    assert p["now_succeed"] == [1, 2] and p["now_fail"] == [5]
    assert p["p_value"] == pytest.approx(1.0) and not p["significant"]
    assert p["collisions"] == {"baseline": 1, "now": 1, "new": [5], "gone": [4], "p_value": 1.0}
    lines = describe(p)
    assert "2 trips now succeed, 1 now fail" in lines[0] and "within chance" in lines[0]
    assert lines[1].startswith("collisions 1 -> 1")


def test_a_lopsided_split_is_called_a_real_difference():
    p = compare(_summary(failed=[]), _summary(failed=list(range(12))))
    assert p["now_fail"] == list(range(12)) and p["significant"]
    assert "a real difference" in describe(p)[0]
    assert "collisions" not in p  # a baseline from before collision_seeds: success only


def test_batches_of_different_lengths_compare_over_the_trips_both_ran():
    p = compare(_summary(failed=[150], trials=200), _summary(failed=[50], trials=100))
    assert p["trials"] == 100
    assert p["now_succeed"] == [] and p["now_fail"] == [50]


def test_other_trips_are_refused_naming_what_differs():
    for key, value in (("seed", 1), ("person", "stress"), ("map", "clinic"), ("scenario", "rearranged")):
        with pytest.raises(ConfigError, match=key):
            compare(_summary(failed=[]), _summary(failed=[], **{key: value}))


def test_a_baseline_that_is_not_a_summary_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no such baseline file"):
        load_baseline(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(ConfigError, match="not a uwbnav simulate --json summary"):
        load_baseline(bad)
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"trials": 3}), encoding="utf-8")
    with pytest.raises(ConfigError, match="missing scenario"):
        load_baseline(partial)
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(ConfigError, match="not a JSON object"):
        load_baseline(listed)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps(_summary(failed=[1], failed_seeds="1 2")), encoding="utf-8")
    with pytest.raises(ConfigError, match="failed_seeds must be a list of trial seeds"):
        load_baseline(wrong)
    wrong.write_text(json.dumps(_summary(failed=[1], trials=0)), encoding="utf-8")
    with pytest.raises(ConfigError, match="trials must be a whole number"):
        load_baseline(wrong)


def test_simulate_compares_with_a_baseline(tmp_path, capsys):
    from uwbnav.cli.main import main

    args = ["simulate", "--trials", "2", "--workers", "1", "--json", "--no-progress"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert len(first["collision_seeds"]) == first["collisions"]
    assert len(first["arrived_trips"]) == first["successes"]
    # a baseline in which both trips failed: whatever succeeds now counts as a gain
    base = dict(first, failed_seeds=[0, 1], collision_seeds=[], arrived_trips={})
    path = tmp_path / "base.json"
    path.write_text(json.dumps(base), encoding="utf-8")
    assert main([*args, "--baseline", str(path)]) == 0
    paired = json.loads(capsys.readouterr().out)["paired"]
    assert paired["trials"] == 2
    assert paired["now_succeed"] == [s for s in (0, 1) if s not in first["failed_seeds"]]
    assert math.isfinite(paired["p_value"])
    # a bad baseline stops before the batch runs, as a usage error
    assert main([*args, "--baseline", str(tmp_path / "nope.json")]) == 2
    assert "no such baseline file" in capsys.readouterr().err
    assert main(["simulate", "--table2", "--baseline", str(path)]) == 2
    assert "--table2 runs none" in capsys.readouterr().err


def _arrived(figs):
    return {str(s): {"time_ratio": tr, "stops": st, "prompts_per_m": pm} for s, (tr, st, pm) in figs.items()}


def test_time_and_stops_are_compared_on_the_trips_both_arrive_in():
    # trip 3 arrives only now (a long one): it must not count against the change
    base = _summary(
        failed=[3, 4], arrived_trips=_arrived({0: (3.0, 10, 2.0), 1: (4.0, 12, 2.5), 2: (5.0, 8, 1.0)})
    )
    now = _summary(
        failed=[4],
        arrived_trips=_arrived({0: (2.5, 6, 2.0), 1: (3.5, 9, 2.0), 2: (5.5, 8, 1.5), 3: (9.0, 30, 4.0)}),
    )
    b = compare(base, now)["both_arrived"]
    assert b["trips"] == 3
    assert b["time_ratio"]["baseline_median"] == 4.0 and b["time_ratio"]["median"] == 3.5
    assert (b["time_ratio"]["lower"], b["time_ratio"]["higher"]) == (2, 1)
    assert b["stops"]["baseline_mean"] == 10.0 and b["stops"]["mean"] == pytest.approx(7.667)
    assert (b["stops"]["lower"], b["stops"]["higher"]) == (2, 0)  # trip 2's tie counts neither way
    assert b["prompts_per_m"]["p_value"] == pytest.approx(1.0)
    line = describe(compare(base, now))[-1]
    assert line.startswith(
        "on the 3 trips both arrive in: time ratio (median) 4.00 -> 3.50 (2 faster, 1 slower"
    )
    assert '"Stop."s per trip 10.00 -> 7.67' in line


def test_a_baseline_without_per_trip_figures_compares_success_only(tmp_path):
    now = _summary(failed=[], arrived_trips=_arrived({0: (3.0, 1, 1.0)}))
    assert "both_arrived" not in compare(_summary(failed=[]), now)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps(_summary(failed=[], arrived_trips=[1, 2])), encoding="utf-8")
    with pytest.raises(ConfigError, match="arrived_trips must map trial seeds"):
        load_baseline(wrong)
    wrong.write_text(json.dumps(_summary(failed=[], arrived_trips={"x": {}})), encoding="utf-8")
    with pytest.raises(ConfigError, match="arrived_trips must map trial seeds"):
        load_baseline(wrong)
