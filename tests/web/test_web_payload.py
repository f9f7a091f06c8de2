"""map_payload: what the page draws, built from plain values, with clear errors."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from web_support import ANCHORS, room_grid

from uwbnav.errors import MapError
from uwbnav.web import map_payload, navmap_payload
from uwbnav.web.payload import CELL_FREE, CELL_INFLATED, CELL_OBSTACLE, rle_decode, rle_encode


def test_cells_round_trip_with_inflation_and_bottom_row_first():
    g, inf = room_grid()
    p = map_payload(g, inf, 0.1, (0.0, 0.0), ANCHORS, [], name="room")
    assert (p["rows"], p["cols"]) == (75, 75)
    codes = rle_decode(p["cells_rle"], 75 * 75).reshape(75, 75)
    assert (codes == CELL_OBSTACLE).sum() == g.sum()
    assert np.array_equal(codes == CELL_OBSTACLE, g)
    assert np.array_equal(codes == CELL_INFLATED, inf & ~g)
    assert codes[35, 29] == CELL_INFLATED and codes[10, 10] == CELL_FREE
    # row-major from row 0 (y = 0, the bottom): one obstacle in the bottom-left corner comes first
    small = np.zeros((3, 4), bool)
    small[0, 0] = True
    assert map_payload(small, None, 1.0, (0, 0), [], [])["cells_rle"] == [CELL_OBSTACLE, 1, CELL_FREE, 11]
    assert len(p["cells_rle"]) < 0.2 * 75 * 75  # a room compresses to few runs


def test_payload_is_plain_json():
    import json

    g, inf = room_grid()
    p = map_payload(g, inf, 0.1, (0.5, -1.0), ANCHORS, [{"name": "door", "x": 1, "y": 2}], name="r")
    again = json.loads(json.dumps(p, allow_nan=False))
    assert again["origin_xy"] == [0.5, -1.0]
    assert again["destinations"] == [{"name": "door", "x": 1.0, "y": 2.0}]
    assert again["anchors"][0] == {"id": "A1", "x": 0.0, "y": 0.0, "z": 2.4}


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"resolution_m": 0.0}, "resolution_m must be > 0"),
        ({"resolution_m": math.nan}, "resolution_m must be finite"),
        ({"origin_xy": (0.0,)}, "origin_xy"),
        ({"inflated": np.zeros((3, 3))}, "inflated grid shape"),
        ({"grid": np.zeros(5)}, "must be 2-D"),
        ({"anchors": [{"x": 1, "y": 2}]}, "anchor #1 has no 'id'"),
        ({"anchors": [{"id": "A9", "x": "1", "y": 2}]}, "anchor A9 x must be a number"),
        ({"destinations": [{"name": "door", "x": 1.0}]}, "destination 'door' y"),
        ({"destinations": [{"x": 1.0, "y": 1.0}]}, "destination #1 has no 'name'"),
    ],
)
def test_bad_values_name_the_problem(kwargs, needle):
    args = {
        "grid": np.zeros((4, 4), bool),
        "inflated": None,
        "resolution_m": 0.1,
        "origin_xy": (0.0, 0.0),
        "anchors": [],
        "destinations": [],
    }
    args.update(kwargs)
    with pytest.raises(MapError, match=needle):
        map_payload(**args)


def test_no_grid_means_anchors_only():
    p = map_payload(None, None, 0.1, (0, 0), ANCHORS, [])
    assert p["rows"] == 0 and p["cells_rle"] == [] and len(p["anchors"]) == 4


def test_navmap_payload_reads_objects_duck_typed():
    g, _ = room_grid()
    dest = SimpleNamespace(name="window", x_m=6.0, y_m=6.0, spoken={"en": "window"})
    nm = SimpleNamespace(
        grid=g,
        resolution_m=0.1,
        origin_xy=(0.0, 0.0),
        anchors=ANCHORS,
        destinations=[dest],
        path="maps/lab/lab.yaml",
    )
    p = navmap_payload(nm, heading_offset_deg=12.5)
    assert p["name"] == "lab" and p["destinations"] == [{"name": "window", "x": 6.0, "y": 6.0}]
    assert p["heading_offset_deg"] == 12.5


def test_rle_edge_cases():
    assert rle_encode(np.array([], dtype=np.uint8)) == []
    assert rle_encode(np.array([1, 1, 1])) == [1, 3]
    with pytest.raises(MapError):
        rle_decode([1, 2], 3)
