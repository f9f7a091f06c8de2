"""Config: every key typed and ranged, errors name file, section.key and value."""

from __future__ import annotations

from pathlib import Path

import pytest

from uwbnav.daemon.config import (
    PARAM_SECTIONS,
    SCHEMA,
    all_keys,
    config_from_dict,
    load_config,
    param_keys,
    params_class,
)
from uwbnav.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_defaults_and_relative_paths(tmp_path):
    p = _write(tmp_path, '[map]\npath = "maps/room.yaml"\n[log]\ndir = "logs"\n')
    cfg = load_config(p)
    assert cfg.map.path == tmp_path / "maps/room.yaml"
    assert cfg.log_dir == tmp_path / "logs"
    assert cfg.uwb.backend == "uart" and cfg.uwb.baud == 115200
    assert cfg.daemon.tick_hz == 10.0
    assert len(cfg.raw_sha256) == 64
    assert cfg.to_dict()["uwb"]["port"] == "/dev/serial0"


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('[map]\npath = "m.yaml"\n[uwb]\nbaud = "fast"\n', "uwb.baud = 'fast': expected an integer"),
        ('[map]\npath = "m.yaml"\n[uwb]\nbaud = 12\n', "uwb.baud = 12: must be at least 1200"),
        ('[map]\npath = "m.yaml"\n[uwb]\nbackend = "usb"\n', "uwb.backend = 'usb': must be one of uart"),
        ('[map]\npath = "m.yaml"\n[uwb]\nbard = 1\n', "uwb.bard: unknown key (did you mean 'baud'?)"),
        ('[map]\npath = "m.yaml"\n[uwbb]\n', "[uwbb]: unknown section (did you mean [uwb]?)"),
        (
            '[map]\npath = "m.yaml"\n[daemon]\nready_tone = 1\n',
            "daemon.ready_tone = 1: expected true or false",
        ),
        ('[map]\npath = "m.yaml"\n[imu]\nheading_offset_deg = nan\n', "must be a finite number"),
        ("[daemon]\n", "map.path: required"),
        ('[map]\npath = "m.yaml"\n[uwb]\nbackend = "replay"\n', "uwb.replay_path: required"),
        ('[map]\npath = "m.yaml"\n[log]\nmax_file_mb = 50\nmax_total_mb = 60\n', "log.max_total_mb = 60.0"),
        ('[map]\npath = "m.yaml"\n[buttons]\nstart_pin = 17\n', "three different pins"),
        ("[map\n", "not valid TOML"),
    ],
)
def test_errors_name_the_key_and_value(tmp_path, text, needle):
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        load_config(p)
    msg = str(e.value)
    assert needle in msg
    assert str(p) in msg
    assert "\n" not in msg


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_config(tmp_path / "nope.toml")


def test_plugin_backend_is_accepted():
    cfg = config_from_dict({"map": {"path": "/m.yaml"}, "uwb": {"backend": "mypkg.mod:factory"}})
    assert cfg.uwb.backend == "mypkg.mod:factory"


def test_every_key_is_documented():
    for section, keys in SCHEMA.items():
        for k in keys:
            assert k.doc, f"{section}.{k.name} has no doc"
            assert k.kind in ("bool", "int", "float", "str", "path", "table")


@pytest.mark.parametrize("section", list(PARAM_SECTIONS))
def test_tunables_map_onto_the_params_fields(tmp_path, section):
    cls = params_class(section)
    if cls is None:
        pytest.skip(f"{section} layer not in this tree yet")
    keys = param_keys(section)
    assert keys, section
    numeric = [k for k in keys if k.kind in ("int", "float") and k.max is not None]
    k = numeric[0]
    ok = k.max if k.kind == "float" else int(k.max)
    cfg = config_from_dict({"map": {"path": "/m.yaml"}, section: {k.name: ok}})
    assert getattr(cfg.params[section], k.name) == ok
    with pytest.raises(ConfigError, match=rf"{section}\.{k.name} = .*must be at most"):
        config_from_dict({"map": {"path": "/m.yaml"}, section: {k.name: k.max * 10 + 1}})
    with pytest.raises(ConfigError, match=rf"{section}\.nonsense_key: unknown key"):
        config_from_dict({"map": {"path": "/m.yaml"}, section: {"nonsense_key": 1}})
    for key in keys:
        assert key.doc and key.unit is not None, f"{section}.{key.name}"


def test_docs_list_every_key():
    text = (REPO / "docs" / "config.md").read_text(encoding="utf-8")
    for section, keys in all_keys().items():
        assert f"[{section}]" in text, section
        for k in keys:
            assert f"`{k.name}`" in text, f"{section}.{k.name} missing from docs/config.md"


@pytest.mark.parametrize("name", ["sim.toml", "helmet.toml"])
def test_shipped_examples_validate(name):
    p = REPO / "examples" / name
    cfg = load_config(p)
    assert cfg.map.path is not None
