"""The simulated IMU's linear acceleration follows what the simulated body does."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from uwbnav.anchors import Anchor
from uwbnav.records import Heading, Say
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.imu import Imu, ImuParams, Motion
from uwbnav.sim.walker import Walker, WalkerParams
from uwbnav.sim.world import SimWorld, WorldParams, make_rngs


def _samples(imu: Imu, motion: Motion, seconds: float) -> np.ndarray:
    t_end = imu.next_t + seconds
    out = []
    while imu.next_t < t_end:
        h = imu.measure(0.0, motion)
        assert h.lin_acc_mps2 is not None
        out.append(h.lin_acc_mps2)
    return np.asarray(out)


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - a.mean(axis=0)) ** 2, axis=1))))


def test_walking_bounces_at_the_step_frequency_standing_does_not():
    p = replace(ImuParams(), head_bump_rate_hz=0.0)
    imu = Imu(p, np.random.default_rng(3))
    still = _samples(imu, Motion(0.0), 10.0)
    _samples(imu, Motion(0.8), 1.0)  # the first step builds up
    walk = _samples(imu, Motion(0.8), 20.0)
    assert _rms(still) < 0.15  # sensor noise and a slow bias only
    assert _rms(walk) > 5 * _rms(still)
    # the vertical bounce's spectrum peaks at the cadence the model ties to 0.8 m/s
    z = walk[:, 2] - walk[:, 2].mean()
    freqs = np.fft.rfftfreq(len(z), 1.0 / p.rate_hz)
    peak_hz = float(freqs[1 + np.argmax(np.abs(np.fft.rfft(z))[1:])])
    assert abs(peak_hz - (p.step_hz_at_rest + p.step_hz_per_mps * 0.8)) < 0.1


def test_bounce_grows_with_speed_and_on_the_spot_steps_are_small():
    p = replace(ImuParams(), head_bump_rate_hz=0.0)
    rms = {}
    for label, m in {"shuffle": Motion(0.3), "brisk": Motion(1.0), "spot": Motion(0.0, on_spot=True)}.items():
        imu = Imu(p, np.random.default_rng(7))
        _samples(imu, m, 1.5)
        rms[label] = _rms(_samples(imu, m, 10.0))
    assert rms["brisk"] > 2.5 * rms["shuffle"]
    assert 0.05 < rms["spot"] < rms["brisk"] / 2.5


def test_head_movements_bump_a_standing_head_now_and_then():
    p = replace(ImuParams(), head_bump_rate_hz=0.5, noise_min_mps2=0.02, noise_max_mps2=0.02, bias_mps2=0.0)
    a = _samples(Imu(p, np.random.default_rng(11)), Motion(0.0), 30.0)
    mag = np.linalg.norm(a, axis=1)
    assert np.mean(mag > 0.25) > 0.02  # some samples feel a nod
    assert np.median(mag) < 0.06  # most are quiet


def test_acceleration_is_seeded_and_leaves_the_heading_stream_as_it_was():
    seq = [Motion(0.0)] * 40 + [Motion(0.6)] * 60

    def run(params: ImuParams) -> list[Heading]:
        imu = Imu(params, np.random.default_rng(5))
        return [imu.measure(10.0, m) for m in seq]

    with_acc, again, without = run(ImuParams()), run(ImuParams()), run(replace(ImuParams(), lin_acc=False))
    assert with_acc == again  # deterministic for a seed
    assert [h.yaw_deg for h in with_acc] == [h.yaw_deg for h in without]  # headings untouched
    assert all(h.lin_acc_mps2 is None for h in without)
    # quantised to the chip's 0.01 m/s² LSB, as a log would store it
    assert all(round(c, 2) == c for h in with_acc for c in h.lin_acc_mps2 or ())


def test_the_world_bounces_the_head_only_while_the_walker_walks():
    room = np.zeros((60, 60), dtype=bool)
    room[0, :] = room[-1, :] = room[:, 0] = room[:, -1] = True
    anchors = [Anchor("A1", 0, 0, 2.4), Anchor("A2", 6, 0, 2.4), Anchor("A3", 6, 6, 2.4)]
    r_walk, r_radio, r_imu, _ = make_rngs(2)
    walker = Walker(1.0, 1.0, 0.0, WalkerParams(wobble_deg=0.0), r_walk, speed_mps=0.8)
    world = SimWorld(Occupancy(room, 0.1), anchors, walker, WorldParams(), radio_rng=r_radio, imu_rng=r_imu)
    recs = world.advance(4.0)
    world.hear(Say(4.0, "go_straight", "Go straight."))
    recs += world.advance(12.0)
    heads = [r for r in recs if isinstance(r, Heading)]
    moving_from = next(t for t, _x, _y, _b in world.track[1:])
    still = np.asarray([h.lin_acc_mps2 for h in heads if h.t < 4.0])
    walking = np.asarray([h.lin_acc_mps2 for h in heads if h.t > moving_from + 1.0])
    assert walker.walked_m > 3.0
    assert len(still) > 50 and len(walking) > 50
    assert _rms(walking) > 4 * _rms(still)
