"""One way to name a map: every command that takes one accepts the same forms."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from uwbnav.cli.maps import resolve_map
from uwbnav.errors import MapError
from uwbnav.planning.mapfile import bundled_map, bundled_map_names, map_in_folder

REPO = Path(__file__).resolve().parents[2]
LAB = REPO / "maps" / "lab" / "lab.yaml"


def test_the_forms_of_a_map_name(tmp_path, monkeypatch):
    assert bundled_map_names() == ["clinic", "lab", "office"]
    assert resolve_map("lab") == LAB == bundled_map("lab")
    assert resolve_map(REPO / "maps" / "lab") == LAB  # a folder holding one
    assert resolve_map(str(REPO / "maps" / "lab") + "/") == LAB
    assert resolve_map(LAB) == LAB
    grid = tmp_path / "room.txt"
    grid.write_text("; resolution: 0.1\n....\n....\n")
    assert resolve_map(grid) == grid
    only_layout = tmp_path / "hall"
    only_layout.mkdir()
    (only_layout / "layout.yaml").write_text("size_m: [4, 4]\n")
    assert map_in_folder(only_layout) == only_layout / "layout.yaml"
    # a file or folder that exists wins over a bundled name
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lab").mkdir()
    (tmp_path / "lab" / "mine.yaml").write_text("image: mine.pgm\n")
    assert resolve_map("lab") == Path("lab") / "mine.yaml"


@pytest.mark.parametrize("bad", ["nowhere", "nowhere.yaml", "maps/lab2"])
def test_an_unknown_map_names_the_option_and_the_forms(bad):
    with pytest.raises(MapError) as e:
        resolve_map(bad, "--map")
    msg = str(e.value)
    assert msg.startswith(f"--map {bad}: map file not found")
    assert "lab" in msg and "clinic" in msg and "folder" in msg


def test_a_folder_without_a_map_is_refused(tmp_path):
    with pytest.raises(MapError, match="no map YAML"):
        resolve_map(tmp_path)


@pytest.mark.parametrize("form", ["lab", "maps/lab", "maps/lab/lab.yaml"])
def test_plan_takes_every_form(form):
    r = subprocess.run(
        [sys.executable, "-m", "uwbnav", "plan", form, "--start", "1.05,0.6", "--goal", "window", "--json"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    assert '"reachable": true' in r.stdout


def test_plan_of_an_unknown_map_is_one_line_exit_2():
    r = subprocess.run(
        [sys.executable, "-m", "uwbnav", "plan", "lab2", "--start", "1,1", "--goal", "window"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert r.returncode == 2 and r.stderr.startswith("uwbnav plan: error: lab2: map file not found")
    assert len(r.stderr.strip().splitlines()) == 1


def test_simulate_takes_a_map_folder(capsys):
    import json

    from uwbnav.cli.main import main

    rc = main(["simulate", "--map", str(REPO / "maps" / "lab"), "--trials", "1", "--workers", "1", "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert json.loads(out.out)["trials"] == 1
