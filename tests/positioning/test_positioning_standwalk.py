"""The particle filter's standing/walking state with the IMU's stand/walk belief (seeded walks)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from uwbnav.positioning import Anchor, Positioner
from uwbnav.positioning.mapfit import FreeSpace
from uwbnav.positioning.params import PositioningParams
from uwbnav.records import Range
from uwbnav.sim.imu import Imu, ImuParams, Motion

#: the filter with the detector's push on (it is off by default)
ON = PositioningParams(stand_walk_weight=1.0)

#: A 20 m × 2.6 m corridor; two anchors side-on where the wearer stops (they say little about
#: the position along it), two far ones at the ends that read long through the crowd.
ANCHORS = [
    Anchor("A1", 10.0, 0.3, 2.4),
    Anchor("A2", 10.0, 2.3, 2.4),
    Anchor("A3", 0.3, 1.3, 2.4),
    Anchor("A4", 19.7, 1.3, 2.4),
]
SPEED, T_GO, T_STOP, T_END = 0.8, 3.0, 10.5, 16.0


def _corridor() -> FreeSpace:
    g = np.zeros((26, 200), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    return FreeSpace.from_grid(g, 0.1)


def _walk(seed: int, *, acc: bool, params: PositioningParams | None = None) -> dict:
    """Stand 3 s, walk along +x at 0.8 m/s, stop at x = 10 and stand; what the cloud did."""
    rng = np.random.default_rng(seed)
    pos = Positioner(ANCHORS, tag_height_m=1.7, free_space=_corridor(), params=params or ON)
    imu = Imu(ImuParams(), np.random.default_rng(seed + 100))
    fixes, share = [], {}
    t, k = 0.0, 0
    while t < T_END:
        t = round(t + 0.125, 6)
        while imu.next_t <= t:
            walking = T_GO <= imu.next_t < T_STOP
            h = imu.measure(90.0, Motion(SPEED if walking else 0.0))
            pos.set_heading(h.t, 90.0, h.lin_acc_mps2 if acc else None)
        a = ANCHORS[k % 4]
        k += 1
        x = 4.0 + SPEED * min(max(t - T_GO, 0.0), T_STOP - T_GO)
        far = a.id in ("A3", "A4")
        err = 0.25 * rng.standard_normal() + (rng.exponential(0.8) if rng.random() < 0.4 else 0.0)
        fix = pos.update(Range(t, a.id, math.dist(a.xyz, (x, 1.3, 1.7)) + (err if far else 0.05 * err)))
        if fix is not None:
            fixes.append((fix.t, fix.x_m, fix.y_m, fix.valid, fix.error_m))
        pf = pos._pf
        for label, at in (("standing", T_GO - 0.2), ("walking", T_GO + 2.0), ("stopped", T_STOP + 1.5)):
            if label not in share and t >= at and pf is not None:
                share[label] = float(pf._weights() @ ~pf.still)
    return {"fixes": fixes, "share": share, "belief": pos.walking_belief(t)}


def test_the_belief_moves_the_clouds_standing_and_walking_mix():
    """The detector's belief reaches the particles: a standing wearer's cloud holds fewer
    walkers, and after a stop the walkers give way sooner. (While walking the ranges already
    favour the walkers; the belief's push, towards a 2 : 1 mix, adds nothing there.)"""
    with_acc = [_walk(s, acc=True)["share"] for s in range(4)]
    without = [_walk(s, acc=False)["share"] for s in range(4)]
    for label in ("standing", "stopped"):
        a = float(np.mean([w[label] for w in with_acc]))
        b = float(np.mean([w[label] for w in without]))
        assert a < b - 0.05, (label, a, b)
    # a walking wearer's cloud stays mostly walking
    assert float(np.mean([w["walking"] for w in with_acc])) > 0.6


def test_without_linear_acceleration_the_filter_is_as_before():
    """Old logs and recordings carry no acceleration: the fixes are the ones the fixed rates
    give, bit for bit, and turning the detector's weight to 0 with acceleration gives them too."""
    old = _walk(7, acc=False)
    off = _walk(7, acc=True, params=replace(PositioningParams(), stand_walk_weight=0.0))
    assert old["belief"] is None and off["belief"] is not None
    assert old["fixes"] == off["fixes"]
    on = _walk(7, acc=True)
    assert on["fixes"] != old["fixes"]  # the belief is used by default


def test_the_detector_cannot_drag_the_cloud_off_when_it_is_wrong():
    """A wrong signal (the helmet reports walking throughout, e.g. a passenger in a lift) shifts
    the mix but the ranges still hold the track: the standing part stays close to the truth."""

    rng = np.random.default_rng(3)
    pos = Positioner(ANCHORS, tag_height_m=1.7, free_space=_corridor())
    pos.gait.p_walking = lambda t: 1.0  # type: ignore[method-assign]
    errs = []
    for k in range(int(12.0 / 0.125)):
        t = 0.125 * (k + 1)
        pos.set_heading(t, 90.0)
        a = ANCHORS[k % 4]
        noise = 0.05 * rng.standard_normal()
        fix = pos.update(Range(t, a.id, math.dist(a.xyz, (10.0, 1.3, 1.7)) + noise))
        if fix is not None and t > 4.0:
            errs.append(math.hypot(fix.x_m - 10.0, fix.y_m - 1.3))
    assert errs and max(errs) < 0.5
