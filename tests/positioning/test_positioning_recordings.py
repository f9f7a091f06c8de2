"""Replay every real recording in tests/data through the Positioner and hold the measured accuracy.

Tolerances are the benchmark figures (docs/positioning.md) plus a small margin, so a regression
shows up here while noise from a refactor does not.
"""

import pytest

from uwbnav.bench.positioning import first_point_calibration, run_positioner
from uwbnav.logs.reader import read_log
from uwbnav.records import Range

pytestmark = pytest.mark.slow  # replays ~20k real ranges; still in the default run

# recording, method -> (max RMSE cm, max error cm) over valid fixes; measured 10.1/24.1, 10.3/32.8, ...
LIMITS = {
    ("lias-static-corners", "filter"): (11.0, 30.0),
    ("lias-static-corners", "robust"): (11.0, 30.0),
    ("lias-static-corners", "ls"): (16.5, 35.0),
    ("lias-moving-corners", "filter"): (11.0, 38.0),
    ("lias-moving-corners", "robust"): (11.5, 38.0),
    ("lias-moving-corners", "ls"): (15.5, 50.0),
}


@pytest.mark.parametrize(("name", "method"), sorted(LIMITS))
def test_lias_accuracy(data_dir, name, method):
    res = run_positioner(data_dir / name, method)
    rmse, worst = LIMITS[(name, method)]
    assert res["rmse_cm"] <= rmse
    assert res["max_cm"] <= worst
    assert res["valid_pct"] >= 98.0


def test_calibration_at_first_point_improves_the_rest(data_dir):
    folder = data_dir / "lias-static-corners"
    ranges = [r for r in read_log(folder / "ranges.jsonl")[0] if isinstance(r, Range)]
    cal, t_end = first_point_calibration(folder, ranges)
    res = run_positioner(folder, "filter", calibration=cal, ranges=ranges, score_after_s=t_end)
    assert res["rmse_cm"] <= 8.0  # the target; measured 7.99
    assert res["max_cm"] <= 25.0


# method -> (max RMSE cm, max error cm, min valid %); measured 29.2/71/18, 33.4/101/58, 38.1/103/70.
# The valid share is held too: a flag that marks everything invalid would pass the 3 m test.
OUTDOOR = {"ls": (33.0, 80.0, 15.0), "robust": (37.0, 115.0, 50.0), "filter": (42.0, 115.0, 60.0)}


@pytest.mark.parametrize("method", sorted(OUTDOOR))
def test_outdoor_nlos_never_flags_a_far_off_fix_valid(data_dir, method):
    res = run_positioner(data_dir / "dwm1001-outdoor-nlos", method)
    rmse, worst, valid_pct = OUTDOOR[method]
    assert res["valid_far_off"] == 0
    assert res["fixes"] > 1000
    assert res["rmse_cm"] <= rmse and res["max_cm"] <= worst
    assert res["valid_pct"] >= valid_pct
