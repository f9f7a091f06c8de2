import pytest
from positioning_helpers import SQUARE, true_range

from uwbnav.positioning import solve_robust


def _ranges(p, extra=None):
    extra = extra or {}
    return {a.id: true_range(a, *p) + extra.get(a.id, 0.0) for a in SQUARE}


def test_exact_ranges_exact_fix():
    p = (2.0, 6.0, 1.6)
    sol = solve_robust(SQUARE, _ranges(p), tag_height_m=1.6)
    assert (sol.x_m, sol.y_m) == pytest.approx(p[:2], abs=1e-4)
    assert sol.rejected == ()


def test_common_offset_is_estimated_when_ranges_read_long_together():
    p = (3.0, 4.0, 1.6)
    sol = solve_robust(SQUARE, _ranges(p, {a.id: 0.2 for a in SQUARE}), tag_height_m=1.6)
    assert sol.offset_m == pytest.approx(0.2, abs=0.01)
    assert (sol.x_m, sol.y_m) == pytest.approx(p[:2], abs=0.01)


def test_nlos_outlier_is_rejected_with_four_anchors():
    p = (1.5, 5.5, 1.6)
    sol = solve_robust(SQUARE, _ranges(p, {"A2": 1.2}), tag_height_m=1.6, offset_sigma_m=None)
    assert sol.rejected == ("A2",)
    assert "A2 rejected as NLOS" in sol.note
    assert (sol.x_m, sol.y_m) == pytest.approx(p[:2], abs=0.02)


def test_three_anchors_cannot_name_an_outlier_but_show_the_residual():
    p = (5.0, 2.0, 1.6)
    r = _ranges(p, {"A1": 1.0})
    sol = solve_robust(SQUARE[:3], {k: r[k] for k in ("A1", "A2", "A3")}, tag_height_m=1.6)
    assert sol.rejected == ()
    assert sol.residual_m > 0.1
