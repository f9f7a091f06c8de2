"""The message catalog: complete in both languages, and clear errors when it is not."""

from __future__ import annotations

import pytest

from uwbnav.errors import ConfigError
from uwbnav.guidance import GUIDE_KEYS, SELECTOR_KEYS, Catalog, CatalogError, format_number


@pytest.fixture(scope="module")
def cat() -> Catalog:
    return Catalog.load()


def test_packaged_catalog_has_english_and_vietnamese(cat):
    assert cat.languages[:2] == ("en", "vi")
    assert cat.language("vi").voice == "vi"
    assert cat.language("vi").decimal_separator == ","


def test_every_phrase_guidance_and_selection_use_exists(cat):
    for lang in cat.languages:
        cat.require(
            (
                *GUIDE_KEYS,
                *SELECTOR_KEYS,
                "ready",
                "compass_calibration",
                "map_changed",
                "waiting_for_position",
                "nearest_place",
            ),
            lang,
        )


def test_paper_prompts(cat):
    assert cat.text("go_straight", "en") == "Go straight."
    assert cat.text("rotate_left", "vi") == "Quay trái."
    assert cat.text("arrived", "en", destination="Kitchen") == "Arrived at goal: Kitchen."


def test_numbers_follow_the_language(cat):
    assert cat.text("goal_distance", "en", distance=2.5) == "Destination in 2.5 metres."
    assert cat.text("goal_distance", "vi", distance=2.5) == "Còn 2,5 mét đến đích."
    assert cat.text("goal_distance", "en", distance=3.0) == "Destination in 3 metres."
    assert format_number(1.04) == "1"
    with pytest.raises(ValueError):
        format_number(float("nan"))


def test_fixed_phrases_have_no_fields(cat):
    fixed = cat.fixed_phrases("vi")
    assert fixed["position_lost"] == "Dừng lại. Mất vị trí."
    assert "arrived" not in fixed  # needs {destination}
    assert all("{" not in v for v in fixed.values())


def test_renderings_cover_field_values(cat):
    r = dict((text, key) for key, text in cat.renderings("en", destination=["Door"], distance=[3.0]))
    assert r["Arrived at goal: Door."] == "arrived"
    assert r["In 3 metres, turn left."] == "turn_ahead_left"
    assert "Go straight." in r
    assert not any("o'clock" in t for t in r)  # where_am_i needs {clock}: not given, left out


def test_wrong_fields_and_unknown_keys_are_errors(cat):
    with pytest.raises(CatalogError, match="needs fields"):
        cat.text("arrived", "en")
    with pytest.raises(CatalogError, match="needs fields"):
        cat.text("go_straight", "en", destination="x")
    with pytest.raises(CatalogError, match="no message 'nope'"):
        cat.text("nope", "en")
    with pytest.raises(CatalogError, match="no language 'fr'"):
        cat.text("go_straight", "fr")


GOOD = """
[languages.en]
voice = "en"
[languages.vi]
voice = "vi"
decimal_separator = ","
[messages.go_straight]
en = "Go straight."
vi = "Đi thẳng."
"""


def test_small_catalog_loads(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text(GOOD, encoding="utf-8")
    c = Catalog.load(f)
    assert c.keys() == ("go_straight",)
    with pytest.raises(CatalogError, match="missing message turn_left"):
        c.require(["go_straight", "turn_left"], "en")


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        (GOOD.replace('vi = "Đi thẳng."', ""), r"\[messages.go_straight\]: missing language vi"),
        (GOOD + '[messages.x]\nen = "{a}"\nvi = "{b}"\n', r"\[messages.x\]: languages use different fields"),
        (GOOD + '[messages.x]\nen = "a"\nvi = "b"\nfr = "c"\n', "language fr is not declared"),
        (GOOD + '[messages.x]\nen = ""\nvi = "b"\n', r"\[messages.x\]: en must be a non-empty string"),
        (GOOD + '[messages.x]\nen = "{a:3}"\nvi = "{a:3}"\n', "plain name"),
        (GOOD + '[messages.x]\nen = "{"\nvi = "b"\n', "bad braces"),
        (GOOD + "[other]\n", "unknown top-level table"),
        (GOOD + "[messages.x\n", "line"),
        ('[messages.x]\nen = "a"\n', "languages"),
        ("[languages.en]\n", "messages"),
        ('[languages.en]\nvoice = 3\n[messages.x]\nen = "a"\n', "voice"),
    ],
)
def test_broken_catalog_names_file_and_key(tmp_path, text, msg):
    f = tmp_path / "broken.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(CatalogError, match=msg) as ei:
        Catalog.load(f)
    assert "broken.toml" in str(ei.value)
    assert isinstance(ei.value, ConfigError) and isinstance(ei.value, ValueError)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(CatalogError, match="cannot read"):
        Catalog.load(tmp_path / "absent.toml")
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(CatalogError, match="UTF-8"):
        Catalog.load(f)
