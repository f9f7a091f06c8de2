"""Phrase airtime: the fitted model against real espeak-ng renderings, in both languages."""

from __future__ import annotations

import shutil

import pytest

from uwbnav.drivers.speech.durations import BASE_RATE_WPM, MODELS, PhraseDurations, model_for
from uwbnav.guidance import Catalog

CAT = Catalog.load()
FIELDS = {"en": {"destination": "the window", "distance": 6, "anchor": "A3", "clock": 3},
          "vi": {"destination": "cửa sổ", "distance": 6, "anchor": "A3", "clock": 3}}  # fmt: skip


def test_the_model_orders_phrases_by_length_and_scales_with_rate() -> None:
    m = model_for("en")
    assert m.duration_s("Stop.") < m.duration_s("Turn left.") < m.duration_s("Going to the door, 6 metres.")
    assert m.duration_s("Turn left.", 160) > m.duration_s("Turn left.", BASE_RATE_WPM)
    assert model_for("vi-vn-x-south") is MODELS["vi"]


def test_without_measuring_the_model_answers_and_the_memo_is_per_voice_and_rate(tmp_path) -> None:
    d = PhraseDurations("en", rate_wpm=160, cache_dir=tmp_path, measure=False)
    assert d.source == "model"
    assert d.duration_s("Turn left.") == pytest.approx(MODELS["en"].duration_s("Turn left.", 160))


@pytest.mark.audio
@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="needs espeak-ng")
@pytest.mark.parametrize("lang", ["en", "vi"])
def test_model_against_real_wavs(lang, tmp_path) -> None:
    """The documented error of the fallback model holds on the whole catalog, at two rates."""
    errors = []
    for rate in (160, 175):
        real = PhraseDurations(lang, rate_wpm=rate, cache_dir=tmp_path)
        assert real.source == "espeak-ng"
        for key in CAT.keys():  # noqa: SIM118 - a Catalog is not a mapping
            fields = {k: v for k, v in FIELDS[lang].items() if k in CAT.fields(key)}
            text = CAT.text(key, lang, **fields)
            wav = real.duration_s(text)
            errors.append(model_for(lang).duration_s(text, rate) - wav)
    rms = (sum(e * e for e in errors) / len(errors)) ** 0.5
    assert rms <= 0.2, f"{lang}: model RMS error {rms:.3f} s over {len(errors)} phrases"
    assert max(abs(e) for e in errors) <= 0.6
    # and the index on disk is reused by a new timer without rendering again
    again = PhraseDurations(lang, rate_wpm=160, cache_dir=tmp_path)
    PhraseDurations._memo.clear()
    again.duration_s(CAT.text("stop", lang))
    assert again.measured == 0
