import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from positioning_helpers import SPREAD_3D, SQUARE, true_range

from uwbnav.errors import AnchorError
from uwbnav.positioning import solve_eq7
from uwbnav.positioning.anchors import anchor_array
from uwbnav.positioning.eq7 import cyclic_system, needs_planar


def test_cyclic_rows_are_the_papers_eq5():
    xyz = anchor_array(SPREAD_3D[:4])
    d = np.array([3.0, 4.0, 5.0, 6.0])
    a, b = cyclic_system(xyz, d**2)
    sq = (xyz**2).sum(axis=1)
    # Row for (2) − (1): A = X1 − X2, B = d2² − |X2|² − d1² + |X1|²; last row is (1) − (4).
    assert np.allclose(a[0], xyz[0] - xyz[1])
    assert b[0] == pytest.approx(d[1] ** 2 - sq[1] - d[0] ** 2 + sq[0])
    assert np.allclose(a[3], xyz[3] - xyz[0])
    assert b[3] == pytest.approx(d[0] ** 2 - sq[0] - d[3] ** 2 + sq[3])


def test_exact_ranges_give_exact_3d_position():
    p = (2.3, 5.1, 1.2)
    sol = solve_eq7(SPREAD_3D, {a.id: true_range(a, *p) for a in SPREAD_3D})
    assert not sol.planar
    assert (sol.x_m, sol.y_m, sol.z_m) == pytest.approx(p, abs=1e-6)
    assert sol.residual_m < 1e-6


def test_coplanar_anchors_solve_2d_with_tag_height_and_say_so():
    assert needs_planar(SQUARE)
    p = (1.5, 5.0, 1.6)
    sol = solve_eq7(SQUARE, [true_range(a, *p) for a in SQUARE], tag_height_m=1.6)
    assert sol.planar
    assert (sol.x_m, sol.y_m, sol.z_m) == pytest.approx(p, abs=1e-6)


def test_coplanar_without_tag_height_estimates_z_below_the_plane():
    p = (3.75, 3.75, 1.2)
    sol = solve_eq7(SQUARE, [true_range(a, *p) for a in SQUARE])
    assert (sol.x_m, sol.y_m, sol.z_m) == pytest.approx(p, abs=1e-6)
    assert "tag height not configured" in sol.note


def test_three_anchors_give_2d_fix():
    p = (5.0, 2.0, 1.0)
    sol = solve_eq7(SQUARE[:3], {a.id: true_range(a, *p) for a in SQUARE[:3]}, tag_height_m=1.0)
    assert sol.planar and sol.anchors == ("A1", "A2", "A3")
    assert (sol.x_m, sol.y_m) == pytest.approx(p[:2], abs=1e-6)


def test_missing_and_nan_ranges_are_left_out():
    p = (2.5, 1.5, 1.0)
    ranges = {a.id: true_range(a, *p) for a in SQUARE}
    ranges["A2"] = math.nan
    sol = solve_eq7(SQUARE, ranges, tag_height_m=1.0)
    assert "A2" not in sol.anchors
    assert (sol.x_m, sol.y_m) == pytest.approx(p[:2], abs=1e-6)


def test_too_few_ranges_raise():
    with pytest.raises(AnchorError, match="at least 3"):
        solve_eq7(SQUARE, {"A1": 3.0, "A2": 4.0}, tag_height_m=1.0)


def test_noise_gives_proportionate_error():
    rng = np.random.default_rng(1)
    p = (3.0, 4.0, 1.5)
    errs = []
    for _ in range(200):
        d = [true_range(a, *p) + rng.normal(0, 0.05) for a in SQUARE]
        s = solve_eq7(SQUARE, d, tag_height_m=1.5)
        errs.append(math.hypot(s.x_m - p[0], s.y_m - p[1]))
    assert 0.01 < float(np.sqrt(np.mean(np.square(errs)))) < 0.10


@settings(max_examples=60, deadline=None)
@given(st.floats(0.2, 7.3), st.floats(0.2, 7.3), st.floats(0.5, 2.0))
def test_exact_ranges_anywhere_in_the_room(x, y, z):
    sol = solve_eq7(SQUARE, [true_range(a, x, y, z) for a in SQUARE], tag_height_m=z)
    assert math.hypot(sol.x_m - x, sol.y_m - y) < 1e-6
