"""The particle filter over free space: particles stay in allowed space, wall links err long."""

import numpy as np

from uwbnav.positioning.mapfit import FreeSpace
from uwbnav.positioning.particles import MapParticleFilter


def _room_with_wall():
    """10 × 10 m at 0.1 m, a full wall at x = 5.0–5.2 m (no door)."""
    g = np.zeros((100, 100), dtype=bool)
    g[:, 50:52] = True
    return FreeSpace.from_grid(g, 0.1)


def _pf(fs, seed=0):
    pf = MapParticleFilter(fs, n=400, accel_sigma_mps2=1.0, rng=np.random.default_rng(seed))
    assert pf.init(0.0, (4.0, 5.0), 0.5)
    return pf


def _kw():
    return dict(sigma_m=0.08, wall_sigma_m=0.1, delay_m_per_m=0.5, delay_max_m=0.25, outlier_share=0.03)


def test_particles_never_in_a_wall():
    fs = _room_with_wall()
    pf = _pf(fs)
    anchor = np.array([9.0, 5.0, 2.5])
    for k in range(1, 40):
        pf.predict_to(0.1 * k)
        # ranges that say "beyond the wall": the cloud piles up at it, never inside or through
        assert pf.update("A", anchor, 1.7, 3.0, **_kw())
    alive = np.isfinite(pf.logw)
    assert fs.allowed_many(pf.x[:, 0], pf.x[:, 1])[alive].all()
    m, _, _ = pf.moments()
    assert m[0] < 5.0


def test_a_long_range_through_a_wall_moves_the_cloud_less_than_a_short_one():
    """NLOS errs long: a reading 0.3 m longer than predicted is believed less than 0.3 m shorter."""
    fs = _room_with_wall()
    anchor = np.array([9.0, 5.0, 2.5])  # behind the wall from the tag at (4, 5)
    d = float(np.hypot(5.0, 0.8))
    moved = {}
    for sign in (+1, -1):
        pf = _pf(fs, seed=3)
        m0, _, _ = pf.moments()
        pf.update("A", anchor, 1.7, d + 0.1 + sign * 0.3, **_kw())  # 0.1: the expected delay
        m1, _, _ = pf.moments()
        moved[sign] = abs(float(m1[0] - m0[0]))
    assert moved[+1] < moved[-1]


def test_wall_grid_agrees_with_the_line_test():
    fs = _room_with_wall()
    xs = np.array([1.0, 4.0, 7.0, 4.9])
    ys = np.array([5.0, 2.0, 5.0, 8.0])
    grid = fs.wall_m_many(xs, ys, "A", (9.0, 5.0))
    line = np.array([fs.wall_m((x, y), "A", (9.0, 5.0)) for x, y in zip(xs, ys, strict=True)])
    assert np.all((grid > 0) == (line > 0))
    assert np.allclose(np.minimum(grid, 0.5), np.minimum(line, 0.5), atol=0.12)


def _open_room():
    return FreeSpace.from_grid(np.zeros((100, 100), dtype=bool), 0.1)


def test_with_a_heading_particles_walk_along_it_and_standing_ones_stay():
    fs = _open_room()
    pf = MapParticleFilter(fs, n=400, accel_sigma_mps2=1.0, rng=np.random.default_rng(1))
    assert pf.init(0.0, (5.0, 5.0), 0.05)
    pf.x[:, 2:] = 0.0
    pf.still[:] = False
    pf.x[:, 2] = 0.8  # walking east at 0.8 m/s, facing east ...
    pf.predict_to(0.01, heading_deg=90.0)
    start = pf.x[:, :2].copy()
    for k in range(1, 9):
        pf.predict_to(0.01 + 0.125 * k, heading_deg=0.0)  # ... then the wearer turns north
    walkers = ~pf.still
    d = pf.x[:, :2] - start
    # the walkers turned with the heading and kept their pace: ~0.8 m north, hardly sideways
    assert 0.5 < np.median(d[walkers, 1]) < 1.1
    assert np.median(np.abs(d[walkers, 0])) < 0.2
    # a particle standing still since the start has not moved at all
    pf2 = MapParticleFilter(fs, n=200, accel_sigma_mps2=1.0, rng=np.random.default_rng(2))
    assert pf2.init(0.0, (5.0, 5.0), 0.05)
    pf2.still[:] = True
    pf2.x[:, 2:] = 0.0
    start = pf2.x[:, :2].copy()
    pf2.predict_to(0.1, heading_deg=90.0)
    stayed = pf2.still
    assert stayed.sum() > 190
    assert np.allclose(pf2.x[stayed, :2], start[stayed])


def test_resampling_keeps_each_particles_heading_offset_and_state():
    fs = _open_room()
    pf = MapParticleFilter(fs, n=300, accel_sigma_mps2=1.0, rng=np.random.default_rng(4))
    assert pf.init(0.0, (5.0, 5.0), 0.5)
    pf.delta[:] = np.arange(300)
    pf.still[:] = np.arange(300) % 2 == 0
    w = np.zeros(300)
    w[[10, 11]] = 0.5
    pf._resample(w)
    assert set(pf.delta) <= {10.0, 11.0}
    assert np.all(pf.still == (pf.delta == 10.0))


def test_an_injected_share_lets_a_stuck_cloud_follow_the_ranges_again():
    fs = _open_room()
    pf = MapParticleFilter(fs, n=300, accel_sigma_mps2=1.0, rng=np.random.default_rng(5))
    assert pf.init(0.0, (2.0, 2.0), 0.2)  # the cloud started a few metres off
    anchors = [np.array(a) for a in ((0.0, 0.0, 2.5), (10.0, 0.0, 2.5), (0.0, 10.0, 2.5))]
    truth = np.array([6.0, 6.0, 1.7])
    assert pf.inject((6.1, 5.9), 0.3, 0.3) > 50
    for k in range(1, 25):
        pf.predict_to(0.125 * k)
        a = anchors[k % 3]
        pf.update(str(k % 3), a, 1.7, float(np.linalg.norm(a - truth)), **_kw())
    m, _, _ = pf.moments()
    assert np.hypot(m[0] - 6.0, m[1] - 6.0) < 0.2
