import json

import pytest
from positioning_helpers import SQUARE, epoch

from uwbnav.errors import CalibrationError
from uwbnav.positioning import Calibration, Positioner, calibrate, load_calibration

H = 1.6
OFFSETS = {"A1": 0.12, "A2": 0.25, "A3": 0.18, "A4": 0.05}


def test_calibrate_recovers_per_anchor_offsets_and_roundtrips(tmp_path):
    ranges = [r for k in range(30) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H, extra=OFFSETS)]
    cal = calibrate(SQUARE, ranges, (2.0, 3.0, H))
    assert cal.meta["measured_m"] == pytest.approx(OFFSETS, abs=1e-4)
    # One pose: only the common part is stored (it cannot be told from body shadowing).
    common = sum(OFFSETS.values()) / 4
    assert cal.offsets_m == pytest.approx({k: common for k in OFFSETS}, abs=1e-6)
    assert cal.meta["expected_gain"] == 0.0
    path = tmp_path / "calib.json"
    cal.save(path)
    again = load_calibration(path)
    assert again.offsets_m == pytest.approx(cal.offsets_m, abs=1e-4)
    assert json.loads(path.read_text())["at"] == [2.0, 3.0, H]


def test_calibration_removes_the_offsets_from_fixes():
    ranges = [r for k in range(20) for r in epoch(SQUARE, 0.1 * k, 5.0, 2.0, H, extra=OFFSETS)]
    pos = Positioner(SQUARE, method="ls", tag_height_m=H, calibration=Calibration(OFFSETS))
    fixes = [f for r in ranges if (f := pos.update(r))]
    assert (fixes[-1].x_m, fixes[-1].y_m) == pytest.approx((5.0, 2.0), abs=1e-6)


def test_calibrate_refuses_too_few_ranges_and_absurd_offsets():
    with pytest.raises(CalibrationError, match="too few ranges"):
        calibrate(SQUARE, epoch(SQUARE, 0.0, 2, 3, H), (2.0, 3.0, H))
    ranges = [r for k in range(20) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H)]
    with pytest.raises(CalibrationError, match="check the --at point"):
        calibrate(SQUARE, ranges, (6.0, 6.0, H))


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[1, 2]", "'offsets_m'"),
        ('{"offsets_m": {"A1": "x"}}', "offsets_m.A1"),
        ('{"offsets_m": {"A1": 9.0}}', "implausible"),
        ("{", "not valid JSON"),
    ],
)
def test_bad_calibration_files_name_file_and_key(tmp_path, text, needle):
    p = tmp_path / "calib.json"
    p.write_text(text)
    with pytest.raises(CalibrationError) as e:
        load_calibration(p)
    assert needle in str(e.value) and "calib.json" in str(e.value)


def test_several_poses_calibrate_each_anchor_shrunk_by_what_the_data_supports():
    headings = [0, 70, 130, 190, 250, 310]  # a full turn: six 60° sectors
    ranges = [r for k in range(30) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H, extra=OFFSETS)]
    cal = calibrate(SQUARE, ranges, (2.0, 3.0, H), headings_deg=headings)
    common = sum(OFFSETS.values()) / 4
    lam = cal.meta["lambda"]["A2"]
    assert 0.7 < lam < 0.9 and cal.meta["poses"]["A2"] == 6
    assert cal.offsets_m["A2"] == pytest.approx(common + lam * (OFFSETS["A2"] - common), abs=1e-4)


def test_calibrate_refuses_offsets_that_contradict_each_other_with_the_numbers():
    bad = {"A1": 0.0, "A2": 0.9, "A3": 0.1, "A4": 0.0}
    ranges = [r for k in range(20) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H, extra=bad)]
    with pytest.raises(CalibrationError, match=r"contradict each other \(A1 \+0.00, A2 \+0.90"):
        calibrate(SQUARE, ranges, (2.0, 3.0, H))


def test_calibrate_accepts_anchors_whose_residues_spread_wide_at_the_right_point():
    # a correct survey of units that differ a lot (0.61 m between the extremes) is not refused:
    # only a wrong point or anchor position is, and a wrong point shows in the geometry
    wide = {"A1": 0.33, "A2": -0.28, "A3": 0.10, "A4": 0.05}
    ranges = [r for k in range(20) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H, extra=wide)]
    cal = calibrate(SQUARE, ranges, (2.0, 3.0, H))
    assert cal.meta["measured_m"] == pytest.approx(wide, abs=1e-4)


def test_calibrate_refuses_a_recording_made_away_from_the_at_point_and_says_where():
    # recorded at (2.0, 3.0), typed as (2.6, 3.0): the offsets follow the geometry of the shift
    ranges = [r for k in range(20) for r in epoch(SQUARE, 0.1 * k, 2.0, 3.0, H)]
    with pytest.raises(
        CalibrationError,
        match=r"fit a recording made 0\.[5-7]\d m from it, at about \((1\.9\d|2\.0\d), 3\.\d\d\)",
    ):
        calibrate(SQUARE, ranges, (2.6, 3.0, H))
    # a small slip of the tape measure is within what per-anchor residues look like
    assert calibrate(SQUARE, ranges, (2.2, 3.0, H)).meta["measured_m"]
