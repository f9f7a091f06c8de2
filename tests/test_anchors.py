"""One anchor model and one parser, whatever file the anchors come from."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from uwbnav.anchors import Anchor, load_anchors, parse_anchors
from uwbnav.errors import AnchorError, MapError
from uwbnav.planning import Layout, load_map

REPO = Path(__file__).resolve().parents[1]
LAB = REPO / "maps" / "lab"


def test_anchors_json_the_map_sidecar_and_the_layout_give_the_same_anchors(tmp_path):
    navmap = load_map(LAB / "lab.yaml")
    layout = Layout.load(LAB / "layout.yaml")
    f = tmp_path / "anchors.json"
    f.write_text(json.dumps({"anchors": [a.to_dict() for a in navmap.anchors]}))
    assert len(navmap.anchors) == 4 and all(type(a) is Anchor for a in navmap.anchors)
    assert list(layout.anchors) == navmap.anchors == load_anchors(f)


def test_the_positioner_the_map_and_the_radio_share_the_one_anchor_type():
    import uwbnav.positioning
    from uwbnav.sim.radio import Radio, RadioParams
    from uwbnav.sim.trial import room_occupancy

    navmap = load_map(LAB / "lab.yaml")
    assert uwbnav.positioning.Anchor is Anchor
    radio = Radio(navmap.anchors, room_occupancy(navmap), RadioParams(), np.random.default_rng(0))
    assert radio.anchors == navmap.anchors


def test_no_other_anchor_class_in_the_package():
    where = []
    for path in (REPO / "src" / "uwbnav").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef) and node.name.endswith("Anchor"):
                where.append(f"{path.relative_to(REPO)} {node.name}")
    assert where == ["src/uwbnav/anchors.py Anchor"]


@pytest.mark.parametrize(
    ("items", "needle"),
    [
        ({"A1": [0, 0, 2]}, "must be a list"),
        ([{"id": "A1", "x": 0, "y": 0}], "anchors[0]: missing key 'z'"),
        ([{"id": "", "x": 0, "y": 0, "z": 1}], "key 'id'"),
        ([{"id": "A", "x": 0, "y": 0, "z": 1}, {"id": "A", "x": 1, "y": 0, "z": 1}], "duplicate anchor id"),
        ([{"id": "A", "x": 1e9, "y": 0, "z": 1}], "from the origin"),
    ],
)
def test_one_parser_one_message_in_anchors_json_and_in_a_map(tmp_path, items, needle):
    with pytest.raises(AnchorError, match="here") as direct:
        parse_anchors(items, "here")
    assert needle in str(direct.value)
    # the same list in a map's sidecar: the same words, as the map loader's MapError
    (tmp_path / "m.txt").write_text("; resolution: 0.1\n....\n....\n")
    (tmp_path / "m.nav.yaml").write_text(json.dumps({"anchors": items}))
    with pytest.raises(MapError) as in_map:
        load_map(tmp_path / "m.txt")
    assert needle in str(in_map.value) and "m.nav.yaml" in str(in_map.value)


def test_a_map_may_carry_fewer_anchors_than_a_fix_needs_but_the_positioner_may_not(tmp_path):
    from uwbnav.anchors import usable_anchors

    two = [Anchor("A", 0.0, 0.0, 2.0), Anchor("B", 5.0, 0.0, 2.0)]
    assert parse_anchors([a.to_dict() for a in two], "m") == two
    with pytest.raises(AnchorError, match="at least 3"):
        usable_anchors(two, "m")
