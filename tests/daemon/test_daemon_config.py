"""Config: every key typed and ranged, errors name file, section.key and value."""

from __future__ import annotations

from pathlib import Path

import pytest

from uwbnav.daemon.config import (
    DOC_BEGIN,
    DOC_END,
    PARAM_SECTIONS,
    SCHEMA,
    all_keys,
    config_from_dict,
    load_config,
    param_keys,
    params_class,
    render_markdown,
    update_markdown,
)
from uwbnav.errors import ConfigError
from uwbnav.records import ButtonEvent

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
def test_tunables_map_onto_the_params_fields(section):
    cls = params_class(section)
    if cls is None:
        pytest.skip(f"{section} layer not in this tree yet")
    keys = param_keys(section)
    assert keys, section
    for key in keys:
        assert key.doc and key.unit is not None, f"{section}.{key.name}"
    numeric = [k for k in keys if k.kind in ("int", "float") and k.max is not None]
    assert numeric, section
    for k in numeric:  # the bounds come from the field metadata and are enforced by the loader
        bad = k.max * 10 + 1 if k.kind == "float" else int(k.max) * 10 + 1
        with pytest.raises(ConfigError, match=rf"{section}\.{k.name} = .*must be at most"):
            config_from_dict({"map": {"path": "/m.yaml"}, section: {k.name: bad}})
    # an in-range value reaches the dataclass (the default of the last key: valid on its own)
    k = numeric[-1]
    value = k.default if k.kind == "int" else float(k.default)
    cfg = config_from_dict({"map": {"path": "/m.yaml"}, section: {k.name: value}})
    assert getattr(cfg.params[section], k.name) == value
    with pytest.raises(ConfigError, match=rf"{section}\.nonsense_key: unknown key"):
        config_from_dict({"map": {"path": "/m.yaml"}, section: {"nonsense_key": 1}})


def test_list_tunables_are_checked_element_by_element():
    keys = {k.name: k for k in param_keys("guidance")}
    if "callout_distances_m" not in keys:
        pytest.skip("no list tunable in this tree")
    with pytest.raises(ConfigError, match=r"guidance\.callout_distances_m\[1\] = 'far': expected a number"):
        config_from_dict({"map": {"path": "/m.yaml"}, "guidance": {"callout_distances_m": [3.0, "far"]}})
    with pytest.raises(ConfigError, match=r"callout_distances_m\[0\] = 1000.0: must be at most"):
        config_from_dict({"map": {"path": "/m.yaml"}, "guidance": {"callout_distances_m": [1000.0]}})


def test_docs_config_md_holds_the_generated_reference_verbatim():
    text = (REPO / "docs" / "config.md").read_text(encoding="utf-8")
    assert render_markdown() in text, (
        "docs/config.md is out of date with the schema: run `python -m uwbnav.daemon.config docs/config.md`"
    )
    for section, keys in all_keys().items():  # and the generated text really covers every key
        assert f"### [{section}]" in text, section
        for k in keys:
            assert f"| `{k.name}` |" in text, f"{section}.{k.name} missing from docs/config.md"


def test_update_markdown_rewrites_only_the_generated_part(tmp_path):
    p = tmp_path / "config.md"
    p.write_text(f"# intro\n\n{DOC_BEGIN}\nOLD CONTENT\n{DOC_END}\n\nafter\n", encoding="utf-8")
    assert update_markdown(p) is True
    text = p.read_text(encoding="utf-8")
    assert text.startswith("# intro\n") and text.endswith("after\n")
    assert render_markdown() in text and "OLD CONTENT" not in text
    assert update_markdown(p) is False  # idempotent
    p.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="markers"):
        update_markdown(p)


@pytest.mark.parametrize("name", ["sim.toml", "sim-vi.toml", "helmet.toml"])
def test_shipped_examples_validate(name):
    p = REPO / "examples" / name
    cfg = load_config(p)
    assert cfg.map.path is not None


def test_bundled_vietnamese_config_selects_the_language():
    from uwbnav.daemon.wiring import build_navigator

    cfg = load_config(REPO / "examples" / "sim-vi.toml")
    assert cfg.daemon.lang == "vi"
    nav = build_navigator(cfg)
    says = [r for r in nav.feed(ButtonEvent(0.0, "select")) if getattr(r, "TYPE", "") == "say"]
    assert says and says[0].text == "cửa ra vào."  # the map sidecar's Vietnamese name
