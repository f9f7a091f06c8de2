"""Radio and IMU models: noise, bias, NLOS, dropouts, schedule, offsets."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uwbnav.anchors import Anchor
from uwbnav.frames import wrap180
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.imu import Imu, ImuParams
from uwbnav.sim.radio import Radio, RadioParams

ANCHORS = [
    Anchor("A1", 0, 0, 2.4),
    Anchor("A2", 7.5, 0, 2.4),
    Anchor("A3", 7.5, 7.5, 2.4),
    Anchor("A4", 0, 7.5, 2.4),
]
EMPTY = Occupancy(np.zeros((75, 75), dtype=bool), 0.1)


def _ranges(radio: Radio, xyz, n: int, bearing=None) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for _ in range(n):
        r = radio.measure(xyz, bearing)
        if r is not None:
            out.setdefault(r.anchor, []).append(r.range_m)
    return out


def test_schedule_is_round_robin_at_the_configured_rate() -> None:
    radio = Radio(ANCHORS, EMPTY, RadioParams(dropout_p=0.0, outage_rate_hz=0.0), np.random.default_rng(0))
    ts, ids = [], []
    for _ in range(80):
        t = radio.next_t
        r = radio.measure((3.0, 3.0, 1.7))
        assert r is not None and r.t == t
        ts.append(t)
        ids.append(r.anchor)
    assert ids[:8] == ["A1", "A2", "A3", "A4"] * 2
    rate = (len(ts) - 1) / (ts[-1] - ts[0])
    assert rate == pytest.approx(RadioParams().rate_hz, rel=0.05)


def test_los_ranges_are_true_plus_offset_plus_gaussian_noise() -> None:
    p = RadioParams(dropout_p=0.0, outage_rate_hz=0.0)
    radio = Radio(ANCHORS, EMPTY, p, np.random.default_rng(2))
    xyz = (3.0, 2.0, 1.7)
    got = _ranges(radio, xyz, 4000)
    for a in ANCHORS:
        err = np.array(got[a.id]) - radio.true_range_m(xyz, a)
        assert float(err.mean()) == pytest.approx(radio.offsets_m[a.id], abs=0.01)
        assert float(err.std()) == pytest.approx(p.sigma_m, rel=0.15)


def test_nlos_reads_long_and_noisier() -> None:
    arr = np.zeros((75, 75), dtype=bool)
    arr[45:55, 10:12] = True  # a cabinet at x 1.0..1.2, y 4.5..5.5
    occ = Occupancy(arr, 0.1)
    p = RadioParams(dropout_p=0.0, outage_rate_hz=0.0, bias_spread_m=0.0, nlos_outlier_p=0.0)
    xyz = (2.0, 3.0, 1.7)  # line to A4 (0, 7.5) crosses the block, lines to A2/A3 do not
    radio = Radio(ANCHORS, occ, p, np.random.default_rng(5))
    assert radio.los_blocked_m(xyz[:2], ANCHORS[3]) > 0.0
    assert radio.los_blocked_m(xyz[:2], ANCHORS[1]) == 0.0
    got = _ranges(radio, xyz, 4000)
    e4 = np.array(got["A4"]) - radio.true_range_m(xyz, ANCHORS[3]) - p.bias_m
    e2 = np.array(got["A2"]) - radio.true_range_m(xyz, ANCHORS[1]) - p.bias_m
    assert e4.mean() > e2.mean() + 0.05
    assert e4.std() > e2.std()
    assert radio.counters["nlos"] > 0


def test_dropouts_and_outages_lose_ranges() -> None:
    p = RadioParams(dropout_p=0.2, outage_rate_hz=0.0)
    radio = Radio(ANCHORS, EMPTY, p, np.random.default_rng(1))
    n = sum(1 for _ in range(2000) if radio.measure((3, 3, 1.7)) is None)
    assert n / 2000 == pytest.approx(0.2, abs=0.03)
    p = RadioParams(dropout_p=0.0, outage_rate_hz=0.5, outage_s=2.0)
    radio = Radio(ANCHORS, EMPTY, p, np.random.default_rng(1))
    res = [radio.measure((3, 3, 1.7)) for _ in range(2000)]
    assert radio.counters["outages"] > 0 and any(r is None for r in res)


def test_anchor_behind_the_head_reads_long() -> None:
    p = RadioParams(dropout_p=0.0, outage_rate_hz=0.0, bias_spread_m=0.0, body_bias_m=0.2)
    xyz = (3.75, 3.75, 1.7)
    front = _ranges(Radio(ANCHORS, EMPTY, p, np.random.default_rng(3)), xyz, 2000, bearing=45.0)  # facing A3
    behind = _ranges(Radio(ANCHORS, EMPTY, p, np.random.default_rng(3)), xyz, 2000, bearing=225.0)
    assert np.mean(behind["A3"]) > np.mean(front["A3"]) + 0.1


def test_imu_reports_true_minus_offset_with_bounded_drift() -> None:
    p = ImuParams()
    imu = Imu(p, np.random.default_rng(0), heading_offset_deg=30.0)
    errs = []
    for _ in range(20 * 600):
        h = imu.measure(100.0)
        errs.append(wrap180(h.yaw_deg + 30.0 - 100.0))
        assert h.calib == (3, 3, 3, 3)
    errs_a = np.array(errs)
    assert np.abs(errs_a).max() < p.drift_max_deg + 5 * p.sigma_deg
    assert abs(float(errs_a.mean())) < p.drift_max_deg
    assert imu.next_t == pytest.approx(20 * 600 / p.rate_hz, abs=0.1)


def test_same_seed_same_ranges() -> None:
    a = [
        Radio(ANCHORS, EMPTY, RadioParams(), np.random.default_rng(9)).measure((1, 2, 1.7)) for _ in range(3)
    ]
    b = [
        Radio(ANCHORS, EMPTY, RadioParams(), np.random.default_rng(9)).measure((1, 2, 1.7)) for _ in range(3)
    ]
    assert a == b
    assert not math.isnan(replace(RadioParams(), sigma_m=0.1).sigma_m)
