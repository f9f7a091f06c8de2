"""Layouts: the bundled maps render from their layout files; rearranging keeps places reachable."""

from __future__ import annotations

import random

import numpy as np
import pytest

from uwbnav.errors import MapError
from uwbnav.planning import Destination, Furniture, Layout, RoutePlanner, load_map, validate_map
from uwbnav.planning.floorgen import generate_floor
from uwbnav.planning.layout import KEEP_CLEAR_M, _rect_point_dist


@pytest.mark.parametrize("name", ["lab", "clinic", "office"])
def test_planning_bundled_map_files_match_their_layout(repo_root, name):
    layout = Layout.load(repo_root / "maps" / name / "layout.yaml")
    nav = load_map(repo_root / "maps" / name / f"{name}.yaml")
    assert (nav.grid == layout.render()).all(), "re-render: Layout.load(...).save(dir, name)"
    assert [d.name for d in nav.destinations] == [d.name for d in layout.destinations]
    assert validate_map(nav) == []
    assert all({"en", "vi"} <= set(d.spoken) for d in nav.destinations)
    assert len(nav.anchors) >= 4


def test_planning_lab_is_the_paper_room(repo_root):
    nav = load_map(repo_root / "maps" / "lab" / "lab.yaml")
    assert nav.grid.shape == (75, 75) and nav.resolution_m == 0.1
    assert nav.width_m == pytest.approx(7.5)
    kinds = {f.kind for f in Layout.load(repo_root / "maps" / "lab" / "layout.yaml").furniture}
    assert {"table", "chair", "cabinet"} <= kinds
    assert len(nav.destinations) >= 4
    assert {(a.x_m, a.y_m) for a in nav.anchors} == {(0.0, 0.0), (7.5, 0.0), (7.5, 7.5), (0.0, 7.5)}


def test_planning_office_every_destination_reaches_every_other(repo_root):
    # the building guidance was not tuned on: its meeting room's 1.0 m door and the aisles
    # between the desk rows must pass a body, every way round
    nav = load_map(repo_root / "maps" / "office" / "office.yaml")
    rp = RoutePlanner(nav)
    places = [(d.x_m, d.y_m) for d in nav.destinations]
    assert len(places) >= 5 and len(nav.anchors) == 6
    for a in places:
        for b in places:
            if a != b:
                assert rp.plan(a, b).reachable, (a, b)


def test_planning_clinic_is_a_big_floor(repo_root):
    nav = load_map(repo_root / "maps" / "clinic" / "clinic.yaml")
    assert nav.width_m >= 40 and nav.height_m >= 40


@pytest.mark.parametrize("seed", range(6))
def test_planning_rearranged_keeps_places_reachable_and_clear(repo_root, seed):
    layout = Layout.load(repo_root / "maps" / "lab" / "layout.yaml")
    new = layout.rearranged(random.Random(seed))
    moved = [f for f, g in zip(layout.furniture, new.furniture, strict=True) if f != g]
    assert moved and all(f.movable for f in moved)
    assert all(f == g for f, g in zip(layout.furniture, new.furniture, strict=True) if not f.movable)
    assert new.unreachable() == []
    for f in new.furniture:
        if f.movable:
            for _, x, y in new.places():
                assert _rect_point_dist(f.rect, x, y) >= KEEP_CLEAR_M - 1e-9
    nav = new.to_navmap()
    rp = RoutePlanner(nav)
    door = nav.doorway_xy
    for d in nav.destinations:
        assert rp.plan(door, (d.x_m, d.y_m)).reachable


def test_planning_rearranged_is_deterministic_for_a_seed(repo_root):
    layout = Layout.load(repo_root / "maps" / "lab" / "layout.yaml")
    assert layout.rearranged(random.Random(3)) == layout.rearranged(random.Random(3))


def test_planning_impossible_rearrangement_raises():
    layout = Layout(
        name="tiny", width_m=1.5, height_m=1.5,
        furniture=(Furniture("crate", 0.2, 0.2, 1.2, 1.2, True),),
        destinations=(Destination("spot", 0.75, 0.75, {"en": "the spot"}),),
    )  # fmt: skip
    with pytest.raises(MapError, match="could not rearrange"):
        layout.rearranged(random.Random(0), attempts=3)


def test_planning_layout_save_renders_the_map(tmp_path, repo_root):
    src = repo_root / "maps" / "lab" / "layout.yaml"
    layout = Layout.load(src)
    nav = load_map(layout.save(tmp_path, "x"))
    assert (nav.grid == layout.render()).all()
    assert nav.destinations == list(layout.destinations) and nav.anchors == list(layout.anchors)
    assert load_map(src).grid.shape == (75, 75)  # a layout loads as a map too


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("size_m: 5\n", "size_m"),
        ("size_m: [5, 5]\nfurniture:\n  - {name: t, rect: [1, 1, 0, 2]}\n", "furniture[0].rect"),
        ("size_m: [5, 5]\nfurniture:\n  - {name: t, rect: [1, 1, 2, 2], movable: maybe}\n", "movable"),
        ("size_m: [5, 5]\ndestinations:\n  - {name: d, x: 9, y: 1}\n", "outside the map"),
    ],
)
def test_planning_bad_layout_names_file_and_field(tmp_path, text, message):
    p = tmp_path / "layout.yaml"
    p.write_text(text)
    with pytest.raises(MapError) as e:
        Layout.load(p)
    assert str(p) in str(e.value) and message in str(e.value)


def test_planning_generated_floor_is_connected():
    layout = generate_floor(60, 60, seed=3)
    assert layout.unreachable() == []
    grid = layout.render()
    assert grid.shape == (600, 600) and 0.05 < grid.mean() < 0.3
    assert np.any([f.movable for f in layout.furniture])
