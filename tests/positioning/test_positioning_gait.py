"""The stand/walk detector on synthetic head accelerations (no simulator: the signals are built here)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwbnav.positioning.gait import GaitParams, StandWalkDetector

RATE_HZ = 20.0


def feed(det: StandWalkDetector, t0: float, seconds: float, signal) -> list[tuple[float, str, float | None]]:
    """Feed ``signal(t) -> (x, y, z)`` at 20 Hz; returns (t, state, belief) after every sample."""
    out = []
    n = round(seconds * RATE_HZ)
    for i in range(n):
        t = t0 + i / RATE_HZ
        det.add(t, signal(t))
        out.append((t, det.current(t), det.p_walking(t)))
    return out


def noise(rng: np.random.Generator, sigma: float = 0.04):
    return lambda t: tuple(float(v) for v in sigma * rng.standard_normal(3))


def walking(rng: np.random.Generator, peak: float = 1.2, hz: float = 1.7, sigma: float = 0.04):
    def f(t: float):
        w = 2.0 * math.pi * hz * t
        v = np.array([0.25 * peak * math.sin(w / 2), 0.4 * peak * math.sin(w + 1.2), peak * math.sin(w)])
        return tuple(float(c) for c in v + sigma * rng.standard_normal(3))

    return f


def test_standing_is_standing_and_walking_is_walking():
    rng = np.random.default_rng(1)
    det = StandWalkDetector()
    still = feed(det, 0.0, 5.0, noise(rng))
    walk = feed(det, 5.0, 5.0, walking(rng))
    stop = feed(det, 10.0, 5.0, noise(rng))
    # after the window has filled, each phase is read as what it is, with a confident belief
    assert {s for t, s, _ in still if t >= 1.5} == {"standing"}
    assert max(p for t, _, p in still if t >= 1.5) < 0.1
    assert {s for t, s, _ in walk if t >= 6.5} == {"walking"}
    assert min(p for t, _, p in walk if t >= 6.5) > 0.9
    assert {s for t, s, _ in stop if t >= 11.5} == {"standing"}
    # and the switch happens within the window (0.8 s) of the change, both ways
    first_walk = next(t for t, s, _ in walk if s == "walking")
    first_stand = next(t for t, s, _ in stop if s == "standing")
    assert 5.0 < first_walk <= 5.0 + 0.85
    assert 10.0 < first_stand <= 10.0 + 0.85


def test_a_head_nod_while_standing_is_not_walking():
    """A quick nod (0.3 s) fills at most two of the window's bins and is ignored. A slow head
    movement (over ~0.4 s) does read as a moment of walking: the filter's soft use of the belief
    has to absorb that (docs/positioning.md)."""
    rng = np.random.default_rng(2)
    base = noise(rng)

    def nod(t: float):
        x, y, z = base(t)
        u = (t - 3.0) / 0.3  # one 0.3 s biphasic nod of 1.2 m/s² peak
        bump = 1.2 * math.sin(2 * math.pi * u) if 0.0 <= u < 1.0 else 0.0
        return (x + 0.6 * bump, y, z + 0.8 * bump)

    det = StandWalkDetector()
    out = feed(det, 0.0, 6.0, nod)
    assert {s for t, s, _ in out if t >= 1.5} == {"standing"}
    # a plain RMS over the window would have called it walking: the nod is that strong
    window = [nod(t) for t in np.arange(2.8, 3.6, 1 / RATE_HZ)]
    rms = math.sqrt(np.mean(np.sum(np.square(np.asarray(window) - np.mean(window, axis=0)), axis=1)))
    assert rms > GaitParams().walk_on_mps2


def test_turning_on_the_spot_and_shuffling_are_borderline_not_confident():
    """Small steps round on the spot bounce like very slow walking: the belief must say so (it
    stays between the confident ends) instead of pretending to know."""
    rng = np.random.default_rng(3)
    det = StandWalkDetector()
    on_spot = feed(det, 0.0, 6.0, walking(rng, peak=0.3, hz=1.2))
    beliefs = [p for t, _, p in on_spot if t >= 1.5]
    assert 0.2 < float(np.median(beliefs)) < 0.95
    brisk = feed(StandWalkDetector(), 0.0, 6.0, walking(rng, peak=2.0, hz=1.8))
    assert float(np.median([p for t, _, p in brisk if t >= 1.5])) > max(beliefs)


def test_hysteresis_keeps_the_state_between_the_thresholds():
    p = GaitParams()
    rng = np.random.default_rng(4)
    det = StandWalkDetector()
    feed(det, 0.0, 3.0, walking(rng, peak=1.5))
    assert det.state == "walking"
    # a faint bounce whose energy stays between the thresholds keeps "walking"; after standing
    # the same bounce keeps "standing"
    faint = walking(rng, peak=0.25, sigma=0.0)
    out = feed(det, 3.0, 3.0, faint)
    energies = []
    for t in np.arange(9.0, 12.0, 1 / RATE_HZ):
        det.add(float(t), faint(float(t)))
        energies.append(det.energy_mps2)
    assert p.stand_on_mps2 < min(energies[20:]) and max(energies[20:]) < p.walk_on_mps2
    assert {s for _, s, _ in out} == {"walking"}
    feed(det, 12.0, 3.0, noise(rng))
    assert det.state == "standing"
    out = feed(det, 15.0, 3.0, faint)
    assert {s for t, s, _ in out if t > 15.8} == {"standing"}


def test_unknown_without_acceleration_stale_or_too_few_samples():
    det = StandWalkDetector()
    assert det.p_walking(0.0) is None and det.current(0.0) == "unknown"
    for i in range(40):
        det.add(i / RATE_HZ, None)  # headings without acceleration (an old log)
    assert det.p_walking(2.0) is None
    rng = np.random.default_rng(5)
    feed(det, 10.0, 3.0, noise(rng))
    assert det.p_walking(13.0) is not None
    assert det.p_walking(13.0 + GaitParams().stale_s + 0.1) is None  # the IMU went quiet
    det.add(1.0, (0.0, 0.0, 0.0))  # time went back: old samples are dropped
    assert det.current(1.0) == "unknown"
    det.add(float("nan"), (0.0, 0.0, 0.0))
    det.add(2.0, (float("inf"), 0.0, 0.0))
    det.add(2.0, ("x", 0.0, 0.0))  # type: ignore[arg-type]
    assert det.current(2.0) == "unknown"


def test_thresholds_must_be_ordered():
    with pytest.raises(ValueError):
        StandWalkDetector(GaitParams(stand_on_mps2=0.3, walk_on_mps2=0.2))
