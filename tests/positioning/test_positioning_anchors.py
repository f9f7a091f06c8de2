import json

import pytest

from uwbnav.errors import AnchorError
from uwbnav.positioning import Anchor, anchors_from_dicts, load_anchors


def _write(tmp_path, doc) -> str:
    p = tmp_path / "anchors.json"
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(p)


def test_load_anchors_reads_contract_file_and_ignores_extra_keys(tmp_path):
    path = _write(
        tmp_path,
        {
            "anchors": [
                {"id": "A1", "x": 0, "y": 0, "z": 2.4, "note": "door"},
                {"id": "A2", "x": 7.5, "y": 0, "z": 2.4},
                {"id": "A3", "x": 7.5, "y": 7.5, "z": 2.4},
            ],
            "units": "m",
        },
    )
    anchors = load_anchors(path)
    assert anchors[0] == Anchor("A1", 0.0, 0.0, 2.4)
    assert [a.id for a in anchors] == ["A1", "A2", "A3"]


def test_recorded_anchor_files_load(data_dir):
    for name in ("lias-static-corners", "lias-moving-corners", "dwm1001-outdoor-nlos"):
        assert len(load_anchors(data_dir / name / "anchors.json")) == 4


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ("{not json", "not valid JSON"),
        ({"anchor": []}, "'anchors'"),
        ({"anchors": [{"id": "A1", "x": 0, "y": 0}]}, "anchors[0]: missing key 'z'"),
        ({"anchors": [{"id": "A1", "x": "0", "y": 0, "z": 1}]}, "key 'x'"),
        ({"anchors": [{"x": 0, "y": 0, "z": 1}]}, "key 'id'"),
        (
            {"anchors": [{"id": "A", "x": 0, "y": 0, "z": 1}, {"id": "A", "x": 1, "y": 0, "z": 1}]},
            "duplicate",
        ),
        (
            {"anchors": [{"id": "A", "x": 0, "y": 0, "z": 1}, {"id": "B", "x": 1, "y": 0, "z": 1}]},
            "at least 3",
        ),
        ({"anchors": [{"id": str(i), "x": float(i), "y": 0, "z": 1} for i in range(4)]}, "one line"),
    ],
)
def test_bad_anchor_files_name_file_and_key(tmp_path, doc, needle):
    path = _write(tmp_path, doc)
    with pytest.raises(AnchorError) as e:
        load_anchors(path)
    assert needle in str(e.value)
    assert "anchors.json" in str(e.value)


def test_missing_file_is_anchor_error(tmp_path):
    with pytest.raises(AnchorError, match="no such anchors file"):
        load_anchors(tmp_path / "nope.json")


def test_anchors_from_dicts_names_its_source():
    with pytest.raises(AnchorError, match=r"maps/lab/map.yaml: anchors\[1\]"):
        anchors_from_dicts(
            [{"id": "A", "x": 0, "y": 0, "z": 1}, {"id": "B", "x": None, "y": 0, "z": 1}], "maps/lab/map.yaml"
        )
