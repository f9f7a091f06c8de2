"""Fixes that respect the map: no valid fix in a wall or off the map, wall-aware links, anchor choice."""

import numpy as np
import pytest
from positioning_helpers import SQUARE, epoch

from uwbnav.positioning import Positioner
from uwbnav.positioning.mapfit import FreeSpace

H = 1.6


def room(walls: bool = False) -> FreeSpace:
    """The 7.5 m square room of SQUARE at 0.1 m, outer wall 0.2 m, optionally a wall at x = 4."""
    g = np.zeros((75, 75), dtype=bool)
    g[:2, :] = g[-2:, :] = g[:, :2] = g[:, -2:] = True
    if walls:
        g[:, 40:42] = True
        g[30:40, 40:42] = False  # a door
    return FreeSpace.from_grid(g, 0.1)


def test_a_fix_that_would_fall_outside_the_map_is_kept_inside():
    # Ranges of a tag 0.3 m outside the room's east wall (what a long NLOS set of ranges gives).
    pos = Positioner(SQUARE, tag_height_m=H, free_space=room())
    fixes = [f for k in range(40) for r in epoch(SQUARE, 0.125 * k, 7.8, 4.7, H) if (f := pos.update(r))]
    assert fixes
    fs = room()
    assert all(fs.allowed(f.x_m, f.y_m) for f in fixes)
    assert max(f.x_m for f in fixes) < 7.3
    assert pos.stats.get("map_corrected", 0) > 0
    # Without the map the same ranges put it outside: the constraint is what keeps it in.
    free = Positioner(SQUARE, tag_height_m=H)
    out = [f for k in range(40) for r in epoch(SQUARE, 0.125 * k, 7.8, 4.7, H) if (f := free.update(r))]
    assert out[-1].x_m > 7.5


def test_a_fix_far_outside_is_kept_on_the_map_and_the_jump_there_is_not_valid():
    pos = Positioner(SQUARE, tag_height_m=H, free_space=room())
    fixes = [f for k in range(40) for r in epoch(SQUARE, 0.125 * k, 9.0, 4.0, H) if (f := pos.update(r))]
    fs = room()
    assert fixes and all(fs.allowed(f.x_m, f.y_m) for f in fixes)
    moved = [f for f in fixes if "into a wall or off the map" in f.note]
    assert moved and not any(f.valid for f in moved)


def test_estimate_does_not_tunnel_through_a_wall():
    fs = room(walls=True)
    x, y, moved = fs.constrain(4.6, 1.0, prev_xy=(3.5, 1.0))
    assert x < 4.0 and moved > 0.5
    x, y, moved = fs.constrain(4.6, 3.5, prev_xy=(3.5, 3.5))  # through the door
    assert (x, y, moved) == pytest.approx((4.6, 3.5, 0.0))


def test_links_through_walls_are_known_and_anchor_health_is_reported():
    fs = room(walls=True)
    assert fs.wall_m((2.0, 1.0), "A2", (7.5, 0.0)) > 0.15
    pos = Positioner(SQUARE, tag_height_m=H, free_space=fs)
    for k in range(40):
        for r in epoch(SQUARE, 0.125 * k, 2.0, 1.0, H):
            pos.update(r)
    health = pos.anchor_health(5.0)
    assert set(health) == {"A1", "A2", "A3", "A4"}
    assert health["A1"].in_use and health["A2"].wall_m > health["A1"].wall_m + 0.1
    assert pos.position_good(5.0)
    assert not pos.position_good(60.0)
    assert set(pos.preferred_anchors(3)) <= {"A1", "A2", "A3", "A4"}
    assert len(pos.preferred_anchors(3)) == 3


def test_a_new_particle_cloud_settles_on_a_few_anchors_before_its_fixes_are_valid():
    pos = Positioner(SQUARE, tag_height_m=H, free_space=room())
    fixes = [f for k in range(6) for r in epoch(SQUARE, 0.125 * k, 3.0, 4.0, H) if (f := pos.update(r))]
    assert fixes
    first = fixes[0]
    assert not first.valid and "settling" in first.note
    assert fixes[-1].valid
    assert (fixes[-1].x_m, fixes[-1].y_m) == pytest.approx((3.0, 4.0), abs=0.15)


def test_without_a_fix_the_bridge_is_asked_for_anchors_off_the_line_it_found():
    """Four anchors on the centre line of a long corridor give no 2-D fix at all: the tag would
    wait for ever. From the nearest anchor heard, the choice adds one off that line."""
    from uwbnav.positioning import Anchor
    from uwbnav.records import Range

    line = [Anchor(f"L{i}", 1.0, 10.0 * i, 2.5) for i in range(4)]
    side = [Anchor("S1", 9.0, 25.0, 2.5), Anchor("S2", 9.0, 5.0, 2.5)]
    g = np.zeros((400, 100), dtype=bool)
    fs = FreeSpace.from_grid(g, 0.1)
    pos = Positioner(line + side, tag_height_m=H, free_space=fs)
    tag = (1.4, 26.0)
    for k in range(16):
        a = line[k % 4]
        r = float(np.linalg.norm(np.array(a.xyz) - np.array((*tag, H))))
        assert pos.update(Range(0.125 * k, a.id, r)) is None  # collinear: no fix
    ask = pos.preferred_anchors()
    assert len(ask) == 4 and "S1" in ask


def test_a_young_cloud_still_as_wide_as_its_start_gives_no_valid_fix():
    """A cloud a few seconds old whose own spread has not narrowed is not yet a fix (its mean can
    be a metre off at a trip's start); an old cloud that widens the same way is judged by its
    error estimate alone."""
    pos = Positioner(SQUARE, tag_height_m=H, free_space=room())
    ranges = (r for k in range(1000) for r in epoch(SQUARE, 0.5 * k, 3.0, 4.0, H))

    def until(t_end: float):
        out = None
        for r in ranges:
            out = pos.update(r) or out
            if r.t >= t_end:
                return out
        raise AssertionError("ran out of ranges")

    assert until(1.0).valid
    pos._pf.init(1.0, (3.0, 4.0), 0.4)  # the cloud widens (as a wide start or a split cloud is)
    young = until(1.0)
    assert pos._pf_sigma > 0.35 and young.error_m <= pos.params.max_error_m
    assert not young.valid and "settling" in young.note
    assert until(5.0).valid
    pos._pf.init(5.0, (3.0, 4.0), 0.4)
    old = until(5.0)
    assert pos._pf_sigma > 0.35 and old.error_m <= pos.params.max_error_m
    assert old.valid


def test_the_ranges_only_track_can_be_re_seated_standing_where_the_cloud_is():
    from uwbnav.positioning.ekf import RangeEKF

    ekf = RangeEKF(
        planar=True, z_m=1.7, range_sigma_m=0.1, accel_sigma_mps2=0.5, offset_walk_m=0.01, anchor_ids=("A1",)
    )
    ekf.init(0.0, np.array([1.0, 2.0, 1.7]), 0.5, 0.1, 0.05, anchor_offsets={"A1": (0.04, 0.02)})
    ekf.kf.x[2, 0] = 0.8  # walking east
    ekf.move_to((3.0, 4.0), 0.2)
    assert ekf.position[:2] == pytest.approx([3.0, 4.0])
    assert ekf.velocity[:2] == pytest.approx([0.0, 0.0])
    assert ekf.horizontal_sigma_m == pytest.approx(0.2 * np.sqrt(2.0))
    # what it learnt of the anchors stays
    assert ekf.offset_m == pytest.approx(0.1) and ekf.anchor_offset_m("A1") == pytest.approx(0.04)


def test_a_fix_from_anchors_in_one_line_is_not_valid_where_its_mirror_image_is_free():
    """Three anchors in a row range the same to a point and to its reflection across the row: a
    fix 2 m from the row could be 4 m off (clinic stress trip 37), unless the map rules the
    mirror image out."""
    from uwbnav.anchors import Anchor

    row = [Anchor("R1", 1.0, 4.0, 2.8), Anchor("R2", 4.0, 4.0, 2.8), Anchor("R3", 7.0, 4.0, 2.8)]
    off = Anchor("O1", 4.0, 7.3, 2.8)

    def run(free: FreeSpace) -> list:
        pos = Positioner([*row, off], tag_height_m=H, free_space=free)
        fixes = [
            f for k in range(24) for r in epoch([*row, off], 0.125 * k, 5.0, 6.0, H) if (f := pos.update(r))
        ]
        assert fixes[-1].valid  # all four heard: no doubt
        # the anchor off the row goes quiet; the row alone is heard from here on
        fixes += [
            f for k in range(24, 60) for r in epoch(row, 0.125 * k, 5.0, 6.0, H) if (f := pos.update(r))
        ]
        return fixes

    late = run(room())[-1]  # the mirror image (5, 2) is free floor
    assert not late.valid and "in one line" in late.note
    g = np.zeros((75, 75), dtype=bool)
    g[:2, :] = g[-2:, :] = g[:, :2] = g[:, -2:] = True
    g[:38, :] = True  # everything south of y = 3.8 is wall: the mirror image is ruled out
    late = run(FreeSpace.from_grid(g, 0.1))[-1]
    assert late.valid and (late.x_m, late.y_m) == pytest.approx((5.0, 6.0), abs=0.2)
