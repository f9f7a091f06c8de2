"""Ideal fixes: the guide told the walker's true position (late by a lag), everything else the product's."""

from __future__ import annotations

import bisect
import math

import pytest

from uwbnav.cli.main import main
from uwbnav.records import Fix, Range
from uwbnav.sim.batch import run_batch
from uwbnav.sim.ideal_fixes import IDEAL_ERROR_M, IdealFixes
from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

LAB = str(bundled_map("lab"))


class _Positioner:
    """Stands in for the product's positioner: a fix per range, invalid every third."""

    def __init__(self) -> None:
        self.n = 0
        self.anchor_note = "A1 fine"

    def update(self, rng: Range) -> Fix | None:
        self.n += 1
        if self.n == 1:
            return None  # not started yet
        return Fix(rng.t, 9.0, 9.0, 1.7, "filter", error_m=0.4, valid=self.n % 3 != 0, note="wall")


def _rng(t: float) -> Range:
    return Range(t=t, anchor="A1", range_m=3.0)


def test_ideal_fixes_are_where_the_walker_was_a_lag_before_and_valid():
    walker = {"xy": (0.0, 0.0)}
    ideal = IdealFixes(_Positioner(), lambda: walker["xy"], lag_s=0.25)
    got = []
    for i in range(20):  # the walker moves 0.1 m east per 0.1 s range
        t = 0.1 * i
        walker["xy"] = (0.1 * i, 0.0)
        got.append(ideal.update(_rng(t)))
    assert got[0] is None  # no fix where the positioner gives none
    for i, fix in enumerate(got[1:], start=1):
        assert fix is not None and fix.valid and fix.error_m == IDEAL_ERROR_M
        assert fix.note == "ideal fix" and fix.method == "filter" and fix.t == pytest.approx(0.1 * i)
        # the newest position at or before 0.25 s earlier: three ranges back
        assert fix.x_m == pytest.approx(max(0.0, 0.1 * (i - 3)), abs=1e-9) and fix.y_m == 0.0
    assert ideal.anchor_note == "A1 fine"  # the rest is the product's positioner


def test_ideal_fixes_refuse_a_lag_out_of_range():
    with pytest.raises(ValueError, match="lag"):
        IdealFixes(_Positioner(), lambda: (0.0, 0.0), lag_s=-0.1)


def test_a_trip_with_ideal_fixes_steers_by_the_true_position():
    def errors(r):
        ts = [q[0] for q in r.track]
        out = []
        for t, x, y, *_ in r.fixes:
            j = min(bisect.bisect_left(ts, t), len(ts) - 1)
            out.append(math.hypot(x - r.track[j][1], y - r.track[j][2]))
        return sorted(out)

    ideal = run_trial(TrialSpec(1, LAB, ideal_fixes_lag_s=0.0))
    assert ideal.fixes and all(valid for _, _, _, valid, _ in ideal.fixes)
    assert max(errors(ideal)) < 0.15  # the truth, at the simulation's own step
    product = errors(run_trial(TrialSpec(1, LAB)))
    got = errors(ideal)
    assert got[len(got) // 2] < product[len(product) // 2]  # closer than the positioner's


def test_a_batch_with_ideal_fixes_says_so():
    d = run_batch("static", 2, 3, LAB, workers=1, ideal_fixes_lag_s=0.2).to_dict()
    assert d["fixes"] == "ideal" and d["ideal_fixes_lag_s"] == 0.2
    assert run_batch("static", 1, 3, LAB, workers=1).to_dict()["fixes"] == "positioner"


def test_simulate_refuses_a_negative_ideal_fix_lag(capsys):
    assert main(["simulate", "--trials", "2", "--ideal-fixes", "-1"]) == 2
    assert "--ideal-fixes" in capsys.readouterr().err
