"""The radio at building scale (device list, reach, handover, host requests) and fix quality."""

import itertools
import math

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.fix_quality import fix_quality
from uwbnav.sim.radio import Radio, RadioParams

ANCHORS = [Anchor(f"A{i}", 5.0 * i, 0.0 if i % 2 else 10.0, 2.8) for i in range(8)]


def corridor() -> Occupancy:
    return Occupancy(np.zeros((100, 400), dtype=bool), 0.1)


def test_the_tag_ranges_with_at_most_four_anchors_and_hands_over_as_it_moves():
    # 25 dB of budget: ~18 m of reach, so the far end's anchors only answer there.
    params = RadioParams(dropout_p=0.0, outage_rate_hz=0.0, link_budget_db=25.0)
    radio = Radio(ANCHORS, corridor(), params, np.random.default_rng(1))
    seen_first, seen_last = set(), set()
    for i in range(400):
        x = 1.0 + 36.0 * i / 400
        r = radio.measure((x, 5.0, 1.7), 90.0)
        assert len(radio.devices) <= 4
        if r is not None:
            (seen_first if i < 40 else seen_last if i > 360 else set()).add(r.anchor)
    assert len(seen_first) == 4
    assert seen_first != seen_last  # handed over to the anchors at the far end


def test_out_of_reach_anchors_do_not_answer():
    far = Radio(ANCHORS, corridor(), RadioParams(link_budget_db=15.0), np.random.default_rng(2))
    assert far.in_reach((1.0, 1.0, 1.7), ANCHORS[1]) is True
    assert far.in_reach((1.0, 1.0, 1.7), ANCHORS[7]) is False


def test_the_bridge_honours_the_hosts_anchor_list():
    radio = Radio(
        ANCHORS, corridor(), RadioParams(dropout_p=0.0, outage_rate_hz=0.0), np.random.default_rng(3)
    )
    radio.request(["A5", "A6", "A7", "A4"])
    got = {r.anchor for _ in range(20) if (r := radio.measure((20.0, 5.0, 1.7), 0.0)) is not None}
    assert got == {"A4", "A5", "A6", "A7"}


class _Trip:
    def __init__(self, fixes, track, world):
        self.fixes, self.track, self.world = fixes, track, world


def test_fix_quality_counts_coverage_errors_and_fixes_in_walls():
    g = np.zeros((20, 20), dtype=bool)
    g[:, 10] = True  # a wall at x = 1.0..1.1
    world = Occupancy(g, 0.1)
    track = [(0.0, 0.5, 0.5, 90.0), (10.0, 0.5, 0.5, 90.0)]
    fixes = [(t * 0.5, 0.5 + (0.1 if t % 2 else 0.0), 0.5, t < 16, 0.1) for t in range(20)]
    fixes.append((9.9, 1.05, 0.5, True, 0.1))  # valid, inside the wall
    q = fix_quality([_Trip(fixes, track, world)])
    assert q["trips"] == 1 and q["valid_fixes"] == 17
    assert q["in_wall"] == 1 and q["in_furniture"] == 0
    assert math.isclose(q["error_max_m"], 0.55, abs_tol=1e-6)
    assert 0.75 < q["coverage"] < 0.9


def test_fix_quality_says_whether_the_fixes_own_error_estimates_are_honest():
    world = Occupancy(np.zeros((20, 20), dtype=bool), 0.1)
    track = [(0.0, 0.5, 0.5, 90.0), (100.0, 0.5, 0.5, 90.0)]
    rng = np.random.default_rng(4)
    # A 2-D Gaussian error of 0.05 m per axis: radial RMS 0.0707 m.
    err = rng.normal(0.0, 0.05, size=(4000, 2))
    honest = [(0.02 * k, 0.5 + ex, 0.5 + ey, True, 0.0707) for k, (ex, ey) in enumerate(err)]
    q = fix_quality([_Trip(honest, track, world)])
    assert math.isclose(q["error_over_sigma"], 1.0, abs_tol=0.05)
    assert 0.58 < q["within_sigma"] < 0.68 and q["within_2sigma"] > 0.96
    assert math.isclose(q["sigma_p50_m"], 0.0707, abs_tol=1e-6)
    inflated = [(t, x, y, v, 3.0 * s) for t, x, y, v, s in honest]
    q = fix_quality([_Trip(inflated, track, world)])
    assert q["within_sigma"] > 0.99 and q["error_over_sigma"] < 0.4


def test_a_trip_without_a_single_fix_counts_as_uncovered_not_as_missing():
    world = Occupancy(np.zeros((20, 20), dtype=bool), 0.1)
    track = [(0.0, 0.5, 0.5, 90.0), (10.0, 0.5, 0.5, 90.0)]
    good = [(0.5 * k, 0.5, 0.5, True, 0.1) for k in range(21)]
    q = fix_quality([_Trip(good, track, world), _Trip([], track, world)])
    assert q["no_fix_trips"] == 1
    assert math.isclose(q["coverage"], 0.5, abs_tol=1e-6)
    far = [(0.5 * k, 0.5 + (0.7 if k == 5 else 0.0), 0.5, True, 0.1) for k in range(21)]
    q = fix_quality([_Trip(far, track, world)])
    assert q["over_0_6_m"] == 1 and q["trips_over_0_6_m"] == 1


def test_bench_positioning_reports_walk_fix_quality_and_update_time():
    from uwbnav.bench.positioning import sim_walks

    out = sim_walks("lab", 1)
    for key in ("coverage", "error_p90_m", "error_max_m", "in_wall", "update_ms_median", "update_ms_p90"):
        assert key in out
    assert out["in_wall"] == 0 and out["coverage"] > 0.9
    assert 0.0 < out["update_ms_median"] < 20.0


def test_a_survey_the_product_refuses_leaves_that_trip_uncalibrated_and_the_batch_goes_on(monkeypatch):
    # trial 41 of batch seed 1 on the clinic: the room's drawn antenna offsets spread 0.70 m over
    # its 16 anchors, which `uwbnav calibrate` rejected as contradicting each other while its
    # limit was 0.6 m (held at that here, so that the survey is refused); this used to end the
    # whole `uwbnav simulate` batch with that error
    from uwbnav.positioning import calibration
    from uwbnav.sim.batch import SEED_STRIDE, BatchSummary

    monkeypatch.setattr(calibration, "MAX_SPREAD_M", 0.6)
    from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

    clinic = str(bundled_map("clinic"))
    refused = run_trial(TrialSpec(1 * SEED_STRIDE + 41, clinic), timeout_s=0.5)
    fine = run_trial(TrialSpec(1 * SEED_STRIDE + 40, clinic), timeout_s=0.5)
    assert not refused.calibrated and fine.calibrated
    assert refused.outcome == "timeout"  # the trip itself ran, on an uncalibrated installation
    summary = BatchSummary("static", 1, [refused, fine], 1.0, person="default", map_name="clinic")
    assert summary.to_dict()["uncalibrated_trips"] == 1


def test_a_correct_survey_of_anchors_whose_offsets_spread_wide_is_accepted():
    # the same room: its offsets (0.70 m apart) are the anchors' own, measured at the right point,
    # so the installation is calibrated (the geometry says the point is right)
    from uwbnav.sim.batch import SEED_STRIDE
    from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

    assert run_trial(TrialSpec(1 * SEED_STRIDE + 41, str(bundled_map("clinic"))), timeout_s=0.5).calibrated


def test_a_wearer_where_the_ranges_only_track_is_trapped_at_a_wall_gets_valid_fixes_again():
    # clinic trial 79 of batch seed 0: the wearer stopped at (12.6, 13.0), where through-wall
    # ranges from the far anchors pulled the ranges-only track into a wall and the map held it
    # at the edge 1.35 m off, while the particle cloud sat 0.02 m from the truth. Every fix was
    # flagged invalid for 140 s ("Stop. Position lost." every 15 s) and the trip timed out; the
    # trapped track is now re-seated at the cloud, and positioning and the trip go on
    from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

    r = run_trial(TrialSpec(79, str(bundled_map("clinic"))))
    assert fix_quality([r])["coverage"] > 0.85
    valid_t = [f[0] for f in r.fixes if f[3]]
    longest_gap = max(b - a for a, b in itertools.pairwise(valid_t))
    assert longest_gap < 20.0
    assert r.outcome == "arrived"


def test_the_fixes_own_1sigma_is_honest_on_simulated_trips():
    # The particle cloud's spread is the fix's 1σ: neither three times the error (which held
    # nearly every fix within it and slowed the guide's track and walk detection) nor too small.
    from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial

    lab = str(bundled_map("lab"))
    q = fix_quality([run_trial(TrialSpec(seed, lab)) for seed in (1, 3)])
    assert q["valid_fixes"] > 300
    assert 0.5 <= q["error_over_sigma"] <= 1.5
    assert q["within_2sigma"] >= 0.9
    assert q["within_sigma"] <= 0.95
