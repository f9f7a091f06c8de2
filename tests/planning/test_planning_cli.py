"""``uwbnav plan`` end to end (a real subprocess, as a user runs it)."""

from __future__ import annotations

import json
import subprocess
import sys


def _plan(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "uwbnav", "plan", *args], capture_output=True, text=True, cwd=cwd, check=False
    )


def test_planning_cli_json_to_named_goal(repo_root, tmp_path):
    png = tmp_path / "route.png"
    p = _plan(
        "maps/lab/lab.yaml",
        "--start",
        "1.05,0.6",
        "--goal",
        "window",
        "--json",
        "--png",
        str(png),
        cwd=repo_root,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) >= {"path", "waypoints", "length_m", "expanded"}
    assert out["waypoints"][0] == [1.05, 0.6] and out["waypoints"][-1] == [6.6, 5.5]
    assert out["length_m"] > 7.0 and out["reachable"] is True
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_planning_cli_bad_input_exits_2_with_one_line(repo_root, tmp_path):
    p = _plan("maps/lab/lab.yaml", "--start", "1,x", "--goal", "window", cwd=repo_root)
    assert p.returncode == 2 and "--start" in p.stderr and "Traceback" not in p.stderr
    p = _plan("maps/lab/lab.yaml", "--start", "1,1", "--goal", "kitchen", cwd=repo_root)
    assert p.returncode == 2 and "kitchen" in p.stderr and "window" in p.stderr
    bad = tmp_path / "m.yaml"
    bad.write_text("image: m.pgm\n")
    p = _plan(str(bad), "--start", "1,1", "--goal", "2,2", cwd=repo_root)
    assert p.returncode == 2 and str(bad) in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_planning_cli_unreachable_exits_1_with_reason(repo_root, tmp_path):
    grid = tmp_path / "walled.txt"
    # the right-hand room is sealed off by a wall
    grid.write_text(
        "; resolution: 0.1\n"
        + "\n".join("#" * 40 if r in (0, 19) else "#" + "." * 18 + "#" + "." * 19 + "#" for r in range(20))
        + "\n"
    )
    p = _plan(str(grid), "--start", "0.5,1.0", "--goal", "3.0,1.0", "--json", cwd=repo_root)
    assert p.returncode == 1, p.stderr
    assert json.loads(p.stdout)["reachable"] is False
    assert "no route" in p.stderr or "unreachable" in p.stderr


def test_planning_cli_point_off_the_map_is_bad_input(repo_root):
    p = _plan("maps/lab/lab.yaml", "--start", "1,1", "--goal", "20,20", "--json", cwd=repo_root)
    assert p.returncode == 2
    assert "outside the map" in p.stderr and len(p.stderr.strip().splitlines()) == 1
