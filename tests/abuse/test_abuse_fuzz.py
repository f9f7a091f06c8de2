"""Fuzz the readers (issue 14): range log, session log (replay), config and map.

For any bytes: a clean error (a ``UwbnavError`` that is also a ``ValueError``, with a message)
or a valid result; never another exception, never a hang. Example counts are bounded so the
whole file runs in seconds; ``deadline`` catches a reader that goes slow on some input.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from uwbnav.errors import UwbnavError

REPO = Path(__file__).resolve().parents[2]
LAB = REPO / "maps" / "lab" / "lab.yaml"
FUZZ = settings(
    max_examples=60,
    deadline=2000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

# Values that make readers stumble: huge and odd numbers, wrong types, deep nesting.
json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**30), max_value=10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)
keys = st.sampled_from(
    [
        "t",
        "type",
        "anchor",
        "range_m",
        "yaw_deg",
        "button",
        "action",
        "calib",
        "x",
        "y",
        "waypoints",
        "priority",
        "destination",
        "state",
        "path",
        "sha256",
        "anchors",
    ]
)
types = st.sampled_from(
    [
        "range",
        "heading",
        "button",
        "fix",
        "plan",
        "say",
        "status",
        "tick",
        "ready",
        "source",
        "navigate",
        "cancel",
        "map",
        "session",
        "reload",
        "zzz",
    ]
)
records = st.fixed_dictionaries(
    {
        "t": st.one_of(
            st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**20), 10**20), json_values
        ),
        "type": st.one_of(types, json_values),
    },
    optional={
        "anchor": st.one_of(st.sampled_from(["A1", "A2", "A3", "A4"]), json_values),
        "range_m": st.one_of(st.floats(-10, 200), json_values),
    },
).flatmap(lambda base: st.dictionaries(keys, json_values, max_size=3).map(lambda extra: {**extra, **base}))


def _line(obj) -> bytes:
    return json.dumps(obj, allow_nan=True).encode()


log_bytes = st.lists(
    st.one_of(records.map(_line), st.binary(max_size=60), st.text(max_size=60).map(str.encode)), max_size=25
).map(lambda ls: b"\n".join(ls))


def _clean(e: Exception) -> None:
    assert isinstance(e, UwbnavError) and isinstance(e, ValueError), repr(e)
    assert str(e).strip(), "an error without a message"
    assert "\n" not in str(e).strip(), f"a multi-line message: {e!r}"


def _write(data: bytes, name: str) -> Path:
    d = Path(tempfile.mkdtemp(prefix="uwbnav-fuzz-"))
    p = d / name
    p.write_bytes(data)
    return p


@FUZZ
@given(data=log_bytes)
def test_range_log_reader(data):
    from uwbnav.logs.reader import read_log

    p = _write(data, "ranges.jsonl")
    try:
        recs, rep = read_log(p)
    except Exception as e:
        _clean(e)
        return
    assert rep.records == len(recs)


_NAV = {}


def _navigator():
    # One config load per process; each example gets a fresh Navigator (it is cheap to build).
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.wiring import build_navigator

    if "cfg" not in _NAV:
        _NAV["cfg"] = load_config(REPO / "examples" / "sim.toml")
    return build_navigator(_NAV["cfg"])


@settings(FUZZ, max_examples=40)
@given(data=log_bytes)
def test_session_log_replay(data):
    from uwbnav.daemon.session_replay import replay
    from uwbnav.planning import load_map

    p = _write(data, "session.jsonl")
    try:
        out = list(replay([p], _navigator(), map_loader=load_map, warn=lambda m: None))
    except Exception as e:
        _clean(e)
        return
    assert all(hasattr(r, "t") for r in out)


toml_values = st.one_of(
    st.integers(-(2**40), 2**40).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(lambda f: repr(f).replace("inf", "inf")),
    st.text(max_size=12).map(json.dumps),
    st.booleans().map(lambda b: "true" if b else "false"),
    st.just("[1, 2]"),
    st.just("{a = 1}"),
)
sections = st.sampled_from(
    [
        "daemon",
        "map",
        "uwb",
        "imu",
        "buttons",
        "speech",
        "log",
        "status_page",
        "sim",
        "positioning",
        "planning",
        "guidance",
        "nope",
    ]
)
config_keys = st.sampled_from(
    [
        "lang",
        "tick_hz",
        "path",
        "watch_interval_s",
        "backend",
        "baud",
        "tag_height_m",
        "rate_hz",
        "host",
        "port",
        "token",
        "max_file_mb",
        "max_total_mb",
        "seed",
        "stale_after_s",
        "lethal_radius_m",
        "body_radius_m",
        "x",
    ]
)


@FUZZ
@given(
    body=st.lists(st.tuples(sections, config_keys, toml_values), max_size=8),
    junk=st.binary(max_size=40),
    use_junk=st.booleans(),
)
def test_config_reader(body, junk, use_junk):
    from uwbnav.daemon.config import load_config

    lines = [f'[map]\npath = "{LAB}"']
    for sec, key, val in body:
        lines.append(f"[{sec}]\n{key} = {val}")
    data = "\n".join(lines).encode() + (b"\n" + junk if use_junk else b"")
    p = _write(data, "config.toml")
    try:
        load_config(p)
    except Exception as e:
        _clean(e)


yaml_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**12), 10**12).map(str),
    st.text(max_size=10).map(json.dumps),
    st.just("[0, 0, 0]"),
    st.just("[1e12, 0, 0]"),
    st.just("{a: 1}"),
    st.just("null"),
)
map_keys = st.sampled_from(
    ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"]
)


@FUZZ
@given(
    fields=st.dictionaries(map_keys, yaml_values, max_size=7),
    pgm=st.one_of(
        st.binary(max_size=80),
        st.tuples(st.integers(0, 100_000), st.integers(0, 100_000), st.integers(0, 70_000)).map(
            lambda whm: b"P5\n%d %d\n%d\n" % whm + b"\xfe" * 64
        ),
    ),
    sidecar=st.one_of(st.none(), st.binary(max_size=60), st.text(max_size=80).map(str.encode)),
)
# an image name that is a line break: its "not found" message once spanned two lines
@example(fields={"image": '"\\n"'}, pgm=b"", sidecar=None)
def test_map_reader(fields, pgm, sidecar):
    from uwbnav.planning import load_map

    d = Path(tempfile.mkdtemp(prefix="uwbnav-fuzz-"))
    doc = {"image": '"m.pgm"', "resolution": "0.1", "origin": "[0, 0, 0]"} | fields
    (d / "m.yaml").write_text("\n".join(f"{k}: {v}" for k, v in doc.items()) + "\n")
    (d / "m.pgm").write_bytes(pgm)
    if sidecar is not None:
        (d / "m.nav.yaml").write_bytes(sidecar)
    try:
        nav = load_map(d / "m.yaml")
    except Exception as e:
        _clean(e)
        return
    assert nav.grid.size > 0
