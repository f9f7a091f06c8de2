"""Real synthesis: pyttsx3 + espeak-ng render a phrase in English and Vietnamese to a WAV.

`.ci/run` installs espeak-ng; the check is that the file holds audible speech of a plausible
length for the phrase, not a header, silence or a one-behind leftover.
"""

from __future__ import annotations

import shutil

import pytest

from uwbnav.drivers.speech.render import RenderWorker, check_speech_wav, wav_stats
from uwbnav.drivers.speech.tones import TONE_NAMES, write_all_tones

PHRASES = [
    ("en", "en", "Turn left, then go straight for five metres."),
    ("vi", "vi", "Rẽ trái, rồi đi thẳng năm mét."),
]

pytestmark = pytest.mark.audio


@pytest.mark.parametrize("engine", ["pyttsx3", "espeak-ng"])
@pytest.mark.parametrize(("lang", "voice", "text"), PHRASES, ids=[p[0] for p in PHRASES])
def test_renders_audible_speech_of_plausible_length(tmp_path, engine, lang, voice, text):
    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    worker = RenderWorker(tmp_path, rate_wpm=170, engines=(engine,))
    try:
        path = worker.submit(text, voice).result(timeout=30)
        assert worker.engine_name == engine, worker.engine_errors
    finally:
        worker.close()
    st = check_speech_wav(path)
    words = len(text.split())
    # 170 wpm is ~0.35 s a word; allow for pauses at commas and the end, and for espeak's pace
    assert 0.15 * words <= st.duration_s <= 1.0 * words + 1.0, st
    assert st.rms > 300 and st.peak > 3000, st
    assert st.rate_hz == 22050


def test_english_and_vietnamese_differ_and_cache_is_per_voice(tmp_path):
    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    worker = RenderWorker(tmp_path, engines=("pyttsx3", "espeak-ng"))
    try:
        en = worker.submit("Go straight", "en").result(timeout=30)
        vi = worker.submit("Go straight", "vi").result(timeout=30)
        again = worker.submit("Go straight", "en").result(timeout=30)
    finally:
        worker.close()
    assert en != vi and again == en
    assert worker.rendered == 2 and worker.cache_hits == 1
    assert en.read_bytes() != vi.read_bytes()


def test_generated_tones_are_short_and_audible(tmp_path):
    paths = write_all_tones(tmp_path)
    assert set(paths) == set(TONE_NAMES)
    for name, path in paths.items():
        st = wav_stats(path)
        assert 0.05 <= st.duration_s <= 0.6, (name, st)
        assert st.peak > 5000, (name, st)
