"""Map loading: ROS YAML + PGM/PNG, text grids, sidecars, and errors naming file and field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uwbnav.anchors import Anchor
from uwbnav.errors import MapError
from uwbnav.planning import NavMap, load_map, save_map
from uwbnav.planning.mapfile import write_pgm


def _ros(tmp: Path, image: str = "m.pgm", **extra) -> Path:
    lines = [f"image: {image}", "resolution: 0.1", "origin: [1.0, 2.0, 0.0]"]
    lines += [f"{k}: {v}" for k, v in extra.items()]
    p = tmp / "m.yaml"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_planning_pgm_is_flipped_and_thresholded(tmp_path):
    img = np.full((3, 4), 254, dtype=np.uint8)
    img[0, 0] = 0  # top-left pixel: occupied, the largest y
    img[2, 3] = 205  # unknown grey: an obstacle for a blind walker
    (tmp_path / "m.pgm").write_bytes(b"P5\n# comment\n4 3\n255\n" + img.tobytes())
    nav = load_map(_ros(tmp_path))
    assert nav.grid.shape == (3, 4)
    assert nav.grid[2, 0] and nav.grid[0, 3]
    assert nav.grid.sum() == 2
    assert nav.origin_xy == (1.0, 2.0)
    assert nav.world_to_cell(1.05, 2.25) == (2, 0)
    assert nav.cell_to_world(2, 0) == pytest.approx((1.05, 2.25))
    assert nav.width_m == pytest.approx(0.4) and nav.height_m == pytest.approx(0.3)


def test_planning_ascii_pgm_and_negate(tmp_path):
    (tmp_path / "m.pgm").write_text("P2\n2 1\n255\n0 255\n")
    assert load_map(_ros(tmp_path)).grid.tolist() == [[True, False]]
    assert load_map(_ros(tmp_path, negate=1)).grid.tolist() == [[False, True]]


def test_planning_png_via_matplotlib(tmp_path):
    import matplotlib.image as mpimg

    img = np.ones((2, 3, 3))
    img[1, 2] = 0.0
    mpimg.imsave(tmp_path / "m.png", img)
    nav = load_map(_ros(tmp_path, image="m.png"))
    assert nav.grid.tolist() == [[False, False, True], [False, False, False]]


def test_planning_text_grid_with_header_and_sidecar(tmp_path):
    p = tmp_path / "room.txt"
    p.write_text("; resolution: 0.5\n; origin: -1, 0\n#..\n...\n")
    (tmp_path / "room.nav.yaml").write_text(
        "destinations:\n  - {name: sofa, x: 0.2, y: 0.2, spoken: {en: the sofa, vi: ghế sofa}}\n"
        "anchors:\n  - {id: A1, x: 0, y: 0, z: 2.4}\n"
    )
    nav = load_map(p)
    assert nav.grid.tolist() == [[False, False, False], [True, False, False]]
    assert nav.resolution_m == 0.5 and nav.origin_xy == (-1.0, 0.0)
    assert nav.destinations[0].spoken["vi"] == "ghế sofa"
    assert nav.anchors == [Anchor("A1", 0.0, 0.0, 2.4)]
    assert nav.destination("SOFA").name == "sofa"


@pytest.mark.parametrize(
    ("yaml_text", "field"),
    [
        ("resolution: 0.1\norigin: [0, 0, 0]\n", "'image'"),
        ("image: m.pgm\norigin: [0, 0, 0]\n", "'resolution'"),
        ("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "'resolution'"),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n", "'origin'"),
        ("image: m.pgm\nresolution: 0.1\norigin: zero\n", "'origin'"),
        ("image: nothere.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", "'image'"),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n", "free_thresh"),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 2\n", "'negate'"),
        ("image: [unclosed\n", "not valid YAML"),
    ],
)
def test_planning_bad_ros_yaml_names_file_and_field(tmp_path, yaml_text, field):
    write_pgm(tmp_path / "m.pgm", np.zeros((2, 2), dtype=bool))
    p = tmp_path / "m.yaml"
    p.write_text(yaml_text)
    with pytest.raises(MapError) as e:
        load_map(p)
    assert str(p) in str(e.value) and field in str(e.value)


def test_planning_bad_images_and_grids(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 3\n255\n" + b"\x00" * 5)
    with pytest.raises(MapError, match="raster"):
        load_map(_ros(tmp_path))
    (tmp_path / "m.pgm").write_bytes(b"P6\n1 1\n255\n\x00\x00\x00")
    with pytest.raises(MapError, match="not a PGM"):
        load_map(_ros(tmp_path))
    t = tmp_path / "g.txt"
    t.write_text("#.\n#x\n")
    with pytest.raises(MapError, match=r"g\.txt:2: column 2"):
        load_map(t)
    t.write_text("#.\n#\n")
    with pytest.raises(MapError, match=r"g\.txt:2: row has 1 cells"):
        load_map(t)
    with pytest.raises(MapError, match="not found"):
        load_map(tmp_path / "missing.yaml")


@pytest.mark.parametrize(
    ("sidecar", "message"),
    [
        ("destinations:\n  - {x: 0.1, y: 0.1}\n", "destinations[0].name"),
        ("destinations:\n  - {name: a, y: 0.1}\n", "missing field 'x'"),
        ("destinations:\n  - {name: a, x: 9, y: 0.1}\n", "outside the map"),
        ("destinations:\n  - {name: a, x: 0.1, y: 0.1, spoken: {en: ''}}\n", "spoken"),
        ("anchors:\n  - {id: A1, x: 0, y: 0}\n", "missing key 'z'"),
        ("places: []\n", "unknown field"),
    ],
)
def test_planning_bad_sidecar_names_file_and_field(tmp_path, sidecar, message):
    (tmp_path / "g.txt").write_text("...\n...\n")
    (tmp_path / "g.nav.yaml").write_text(sidecar)
    with pytest.raises(MapError) as e:
        load_map(tmp_path / "g.txt")
    assert "g.nav.yaml" in str(e.value) and message in str(e.value)


def test_planning_save_and_reload_round_trip(tmp_path):
    grid = np.zeros((5, 7), dtype=bool)
    grid[0, 6] = grid[4, 0] = True
    nav = NavMap(grid, 0.2, (0.5, -1.0), anchors=[Anchor("A", 0.0, 0.0, 2.0)])
    back = load_map(save_map(nav, tmp_path, "r"))
    assert (back.grid == grid).all()
    assert back.resolution_m == 0.2 and back.origin_xy == (0.5, -1.0)
    assert back.anchors == [Anchor("A", 0.0, 0.0, 2.0)]
