"""GuidanceParams: every field documented and bounded; bad values name the key."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, fields

import pytest

from uwbnav.errors import ConfigError
from uwbnav.guidance import GuidanceParams


def test_every_field_has_default_unit_bounds_and_reason():
    p = GuidanceParams()
    for f in fields(GuidanceParams):
        md = f.metadata
        assert {"unit", "min", "max", "doc"} <= set(md), f.name
        assert len(md["doc"]) > 30, f.name
        v = getattr(p, f.name)
        for x in v if isinstance(v, tuple) else (v,):
            assert md["min"] <= x <= md["max"], f.name


def test_required_names_exist():
    for name in (
        "straight_deg",
        "rotate_deg",
        "hysteresis_deg",
        "arrival_radius_m",
        "arrival_confirm_fixes",
        "repeat_interval_s",
        "effect_s",
        "callout_distances_m",
        "off_route_m",
        "stale_fix_s",
        "lost_confirm_s",
    ):
        assert hasattr(GuidanceParams(), name)


def test_frozen():
    with pytest.raises(FrozenInstanceError):
        GuidanceParams().straight_deg = 3.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"straight_deg": 2.0}, "guidance.straight_deg"),
        ({"arrival_radius_m": float("nan")}, "guidance.arrival_radius_m"),
        ({"repeat_interval_s": "5"}, "guidance.repeat_interval_s"),
        ({"arrival_confirm_fixes": True}, "guidance.arrival_confirm_fixes"),
        ({"arrival_confirm_fixes": 2.5}, "whole number"),
        ({"hysteresis_deg": 16.0}, "hysteresis_deg"),
        ({"straight_deg": 45.0, "rotate_deg": 60.0}, "rotate_deg"),
        ({"rotate_deg": 170.0, "hysteresis_deg": 12.0, "straight_deg": 20.0}, "below 180"),
        ({"callout_distances_m": [6.0, 0.1]}, "callout_distances_m"),
        ({"callout_distances_m": "6"}, "callout_distances_m"),
    ],
)
def test_bad_values_name_the_key(kw, msg):
    with pytest.raises(ConfigError, match=msg):
        GuidanceParams(**kw)


def test_toml_list_becomes_sorted_tuple():
    p = GuidanceParams(callout_distances_m=[3, 10.0])
    assert p.callout_distances_m == (10.0, 3.0)
    assert hash(p)
