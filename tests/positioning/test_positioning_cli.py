import json
import subprocess
import sys

import pytest

from uwbnav.cli.main import main

STATIC = "lias-static-corners"


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "uwbnav", *args], capture_output=True, text=True, cwd=cwd)


def _head(src, dst, n, *, cut_last=False):
    lines = src.read_text().splitlines(keepends=True)[:n]
    if cut_last:
        lines[-1] = lines[-1][: len(lines[-1]) // 2]
    dst.write_text("".join(lines))


@pytest.mark.parametrize("method", ["ls", "robust", "filter"])
def test_locate_prints_json_lines_fixes(data_dir, tmp_path, method):
    d = data_dir / STATIC
    log = tmp_path / "r.jsonl"
    _head(d / "ranges.jsonl", log, 80, cut_last=True)  # a crash cut the last line
    p = _run(
        "locate",
        "--anchors",
        str(d / "anchors.json"),
        str(log),
        "--method",
        method,
        "--tag-height",
        "0.965",
        "--json",
    )
    assert p.returncode == 0, p.stderr
    fixes = [json.loads(line) for line in p.stdout.splitlines()]
    assert len(fixes) >= 15
    for f in fixes:
        assert {"t", "x", "y", "z", "valid", "method"} <= set(f)
        assert f["method"] == method
    assert "cut off" in p.stderr


def test_locate_skips_garbage_lines_with_a_warning(data_dir, tmp_path):
    d = data_dir / STATIC
    log = tmp_path / "r.jsonl"
    lines = (d / "ranges.jsonl").read_text().splitlines()[:40]
    lines.insert(5, "garbage {")
    lines.insert(9, '{"t": 1.0, "anchor": "A1", "range_m": "NaN"}')
    lines.insert(12, '{"t": 1.0, "anchor": "A0", "range_m": 200.0}')
    log.write_text("\n".join(lines) + "\n")
    p = _run("locate", "--anchors", str(d / "anchors.json"), str(log), "--tag-height", "0.965")
    assert p.returncode == 0, p.stderr
    assert ":6: not valid JSON" in p.stderr
    assert p.stdout.count("\n") >= 8
    first = json.loads((d / "truth.jsonl").read_text().splitlines()[0])
    valid = [f for f in map(json.loads, p.stdout.splitlines()) if f["valid"]]
    assert valid and all(abs(f["x"] - first["x"]) < 0.3 and abs(f["y"] - first["y"]) < 0.3 for f in valid)


def test_locate_bad_files_exit_2_with_one_line(data_dir, tmp_path, capsys):
    d = data_dir / STATIC
    bad = tmp_path / "anchors.json"
    bad.write_text('{"anchors": [{"id": "A1", "x": 0, "y": 0}]}')
    assert main(["locate", "--anchors", str(bad), str(d / "ranges.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "missing key 'z'" in err
    assert main(["locate", "--anchors", str(d / "anchors.json"), str(tmp_path / "none.jsonl")]) == 2
    assert "no such log file" in capsys.readouterr().err
    rc = main(
        ["locate", "--anchors", str(d / "anchors.json"), str(d / "ranges.jsonl"), "--calibration", str(bad)]
    )
    assert rc == 2 and "offsets_m" in capsys.readouterr().err


def test_calibrate_then_locate_with_the_calibration(data_dir, tmp_path):
    d = data_dir / STATIC
    log = tmp_path / "p1.jsonl"
    _head(d / "ranges.jsonl", log, 200)  # the first static point
    first = json.loads((d / "truth.jsonl").read_text().splitlines()[0])
    out = tmp_path / "calib.json"
    p = _run(
        "calibrate",
        "--anchors",
        str(d / "anchors.json"),
        str(log),
        f"--at={first['x']},{first['y']},{first['z']}",
        "-o",
        str(out),
    )  # "=": x < 0
    assert p.returncode == 0, p.stderr
    offsets = json.loads(out.read_text())["offsets_m"]
    assert set(offsets) == {"A0", "A2", "A4", "A6"}
    assert all(0.1 < v < 0.3 for v in offsets.values())  # the README: ranges read 10-27 cm long
    assert "expected help" in p.stdout and "measured" in p.stdout
    p = _run(
        "locate",
        "--anchors",
        str(d / "anchors.json"),
        str(log),
        "--calibration",
        str(out),
        "--method",
        "ls",
        "--tag-height",
        "0.965",
    )
    fixes = [json.loads(line) for line in p.stdout.splitlines()]
    err = max(abs(f["x"] - first["x"]) + abs(f["y"] - first["y"]) for f in fixes)
    # One pose stores the common offset only (its per-anchor part is that pose's shadowing), so
    # the fix at the same point is no longer fitted to it exactly: 0.11 (|dx| + |dy|, metres).
    assert err < 0.2


def test_calibrate_without_height_is_bad_usage(data_dir, tmp_path, capsys):
    d = data_dir / STATIC
    rc = main(
        [
            "calibrate",
            "--anchors",
            str(d / "anchors.json"),
            str(d / "ranges.jsonl"),
            "--at",
            "1,2",
            "-o",
            str(tmp_path / "c.json"),
        ]
    )
    assert rc == 2 and "--tag-height" in capsys.readouterr().err


def test_locate_names_unknown_anchor_ids_and_refuses_a_log_of_only_unknown_ones(
    data_dir, tmp_path, capsys, caplog
):
    d = data_dir / STATIC
    lines = (d / "ranges.jsonl").read_text().splitlines()[:60]
    some = tmp_path / "some.jsonl"
    some.write_text("\n".join(x.replace('"A0"', '"B0"') for x in lines) + "\n")
    assert main(["locate", "--anchors", str(d / "anchors.json"), str(some), "--tag-height", "0.965"]) == 0
    assert capsys.readouterr().out.count("\n") >= 10  # three anchors still give fixes
    assert "B0 (" in caplog.text and caplog.text.count("B0") == 1  # reported once, with a count
    none = tmp_path / "none.jsonl"
    none.write_text("\n".join(x.replace('"A', '"B') for x in lines) + "\n")
    assert main(["locate", "--anchors", str(d / "anchors.json"), str(none)]) == 2
    err = capsys.readouterr().err
    assert "no range names an anchor" in err and "anchors: A0, A2, A4, A6" in err


def test_locate_warns_about_a_calibration_for_other_anchors(data_dir, tmp_path, caplog):
    d = data_dir / STATIC
    log = tmp_path / "r.jsonl"
    _head(d / "ranges.jsonl", log, 40)
    cal = tmp_path / "calib.json"
    cal.write_text('{"offsets_m": {"A0": 0.2, "X9": 0.1}}')
    assert main(["locate", "--anchors", str(d / "anchors.json"), str(log), "--calibration", str(cal)]) == 0
    assert "no offset for anchor(s) A2, A4, A6" in caplog.text and "X9" in caplog.text


def test_calibrate_unwritable_output_is_bad_input_naming_the_option(data_dir, tmp_path, capsys):
    d = data_dir / STATIC
    log = tmp_path / "p1.jsonl"
    _head(d / "ranges.jsonl", log, 120, cut_last=True)
    first = json.loads((d / "truth.jsonl").read_text().splitlines()[0])
    at = f"--at={first['x']},{first['y']},{first['z']}"
    bad_out = tmp_path / "no" / "such" / "dir" / "c.json"
    assert main(["calibrate", "--anchors", str(d / "anchors.json"), str(log), at, "-o", str(bad_out)]) == 2
    err = capsys.readouterr().err
    assert f"-o {bad_out}" in err and "cut off" in err  # the damaged tail was reported too


def test_calibrate_takes_negative_coordinates_as_typed_and_range_checks_heights(data_dir, tmp_path, capsys):
    d = data_dir / STATIC
    log = tmp_path / "p1.jsonl"
    _head(d / "ranges.jsonl", log, 200)
    out = tmp_path / "c.json"
    args = ["calibrate", "--anchors", str(d / "anchors.json"), str(log), "--at", "-1.9987,-1.3791"]
    assert main([*args, "--tag-height", "0.965", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    # one pose: it says what it expects, with the reference figures, and that it never hurts
    assert "never worse than no calibration" in said and "full turn" in said and "%" in said
    assert main([*args, "--tag-height", "7", "-o", str(out)]) == 2
    assert "--tag-height" in capsys.readouterr().err


def test_locate_refuses_an_absurd_tag_height_and_warns_when_time_runs_backwards(data_dir, tmp_path, caplog):
    d = data_dir / STATIC
    log = tmp_path / "back.jsonl"
    lines = (d / "ranges.jsonl").read_text().splitlines()[:60]
    log.write_text("\n".join(lines + lines[:8]) + "\n")
    base = ["locate", "--anchors", str(d / "anchors.json"), str(log)]
    assert main([*base, "--tag-height", "-2"]) == 2
    assert main([*base, "--tag-height", "0.965"]) == 0
    assert "time runs backwards" in caplog.text


def test_calibrate_at_a_mistyped_point_is_refused_saying_where_the_recording_was_made(
    data_dir, tmp_path, capsys
):
    # the first static point of the real recording, typed 0.7 m off in x: the ranges' geometry
    # says so, and where the recording seems to have been made (near the true point)
    d = data_dir / STATIC
    log = tmp_path / "p1.jsonl"
    _head(d / "ranges.jsonl", log, 200)
    first = json.loads((d / "truth.jsonl").read_text().splitlines()[0])
    at = f"--at={first['x'] + 0.7},{first['y']},{first['z']}"
    assert (
        main(
            ["calibrate", "--anchors", str(d / "anchors.json"), str(log), at, "-o", str(tmp_path / "c.json")]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "fit a recording made" in err and "check the --at point" in err
    where = err.split("at about (")[1].split(")")[0]
    x, y = (float(v) for v in where.split(","))
    assert abs(x - first["x"]) < 0.25 and abs(y - first["y"]) < 0.25
    assert not (tmp_path / "c.json").exists()
