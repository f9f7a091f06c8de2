"""Coasting: a gap in the ranges bridged by the particle cloud walked on by the IMU (seeded walks)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from uwbnav.positioning import Anchor, Positioner
from uwbnav.positioning.mapfit import FreeSpace
from uwbnav.positioning.params import PositioningParams
from uwbnav.records import Range
from uwbnav.sim.imu import Imu, ImuParams, Motion

#: A 20 m × 2.6 m corridor with an anchor in each corner.
ANCHORS = [
    Anchor("A1", 0.3, 0.3, 2.4),
    Anchor("A2", 19.7, 0.3, 2.4),
    Anchor("A3", 19.7, 2.3, 2.4),
    Anchor("A4", 0.3, 2.3, 2.4),
]
SPEED, T_GO, T_END = 0.8, 2.0, 12.0


def _corridor() -> FreeSpace:
    g = np.zeros((26, 200), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    return FreeSpace.from_grid(g, 0.1)


def _true_x(t: float) -> float:
    return 3.0 + SPEED * max(0.0, t - T_GO)


def _walk(gap: tuple[float, float], params: PositioningParams | None = None, seed: int = 1):
    """Stand 2 s, then walk along +x (heading 90°) at 0.8 m/s; no range arrives within ``gap``.

    Returns (positioner, fixes as (t, x, y, valid, note, from_coast)).
    """
    rng = np.random.default_rng(seed)
    pos = Positioner(ANCHORS, tag_height_m=1.7, free_space=_corridor(), params=params or PositioningParams())
    imu = Imu(ImuParams(), np.random.default_rng(seed + 100))
    fixes = []
    t, k = 0.0, 0
    while t < T_END:
        t = round(t + 0.125, 6)
        while imu.next_t <= t:
            h = imu.measure(90.0, Motion(SPEED if imu.next_t >= T_GO else 0.0))
            pos.set_heading(h.t, 90.0, h.lin_acc_mps2)
            f = pos.coast(h.t)
            if f is not None:
                fixes.append((f.t, f.x_m, f.y_m, f.valid, f.note, True))
        if gap[0] <= t < gap[1]:
            continue
        a = ANCHORS[k % 4]
        k += 1
        r = math.dist(a.xyz, (_true_x(t), 1.3, 1.7)) + 0.03 * rng.standard_normal()
        f = pos.update(Range(t, a.id, r))
        if f is not None:
            fixes.append((f.t, f.x_m, f.y_m, f.valid, f.note, False))
    return pos, fixes


def test_a_gap_in_the_ranges_is_bridged_by_the_cloud_walking_on():
    pos, fixes = _walk((6.0, 7.5))
    coast = [f for f in fixes if f[5]]
    assert coast and all("coasting on the IMU" in f[4] for f in coast)
    assert all(6.0 < f[0] < 7.6 for f in coast)
    valid = [f for f in coast if f[3]]
    # valid most of a second into the gap (the guide calls the position lost 1 s after the last valid
    # fix), and honest: the cloud's walkers and the ones that stopped drift apart along the
    # corridor, and once that spread passes max_error_m the fix says so by itself
    assert valid and max(f[0] for f in valid) >= 6.8
    errs = [math.hypot(f[1] - _true_x(f[0]), f[2] - 1.3) for f in valid]
    assert max(errs) < 0.3, errs
    late = [f for f in coast if not f[3]]
    assert all("uncertain position" in f[4] for f in late)
    # the ranges take over from the cloud: no restart, valid again at once
    assert pos.stats.get("coast_reseat", 0) == 1 and "reinit_gap" not in pos.stats
    # (valid again once three anchors are heard anew, a quarter of a second)
    after = [f for f in fixes if not f[5] and f[0] >= 7.5]
    assert all(f[3] for f in after if f[0] >= 7.9)
    assert all(math.hypot(f[1] - _true_x(f[0]), f[2] - 1.3) < 0.3 for f in after)


def test_without_coasting_the_fixes_stop_and_the_track_restarts():
    pos, fixes = _walk((6.0, 7.5), params=replace(PositioningParams(), coast_s=0.0))
    assert not any(f[5] for f in fixes)
    assert not any(6.0 < f[0] < 7.5 for f in fixes)
    assert pos.stats.get("reinit_gap", 0) == 1 and "coast_reseat" not in pos.stats


def test_coasting_ends_after_coast_s_and_a_long_gap_restarts_the_track():
    params = PositioningParams()
    pos, fixes = _walk((6.0, 10.0))
    coast = [f for f in fixes if f[5]]
    last_range = max(f[0] for f in fixes if not f[5] and f[0] < 6.0)
    assert coast and max(f[0] for f in coast) <= last_range + params.coast_s + 1e-9
    assert pos.stats.get("reinit_gap", 0) == 1 and "coast_reseat" not in pos.stats


def test_coast_asks_for_nothing_it_cannot_give():
    pos = Positioner(ANCHORS, tag_height_m=1.7, free_space=_corridor())
    assert pos.coast(1.0) is None  # no track yet
    pos.set_heading(1.0, 90.0)
    for bad in (float("nan"), "x", None):
        assert pos.coast(bad) is None  # type: ignore[arg-type]
    no_map = Positioner(ANCHORS, tag_height_m=1.7)
    for k in range(40):
        a = ANCHORS[k % 4]
        no_map.update(Range(0.125 * k, a.id, math.dist(a.xyz, (5.0, 1.3, 1.7))))
    no_map.set_heading(5.5, 90.0)
    assert no_map.coast(5.5) is None  # coasting needs the map's particle cloud
