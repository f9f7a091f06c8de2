"""Real synthesis: pyttsx3 + espeak-ng render a phrase in English and Vietnamese to a WAV.

`.ci/run` installs espeak-ng; the check is that the file holds audible speech of a plausible
length for the phrase, not a header, silence or a one-behind leftover.
"""

from __future__ import annotations

import ctypes.util
import shutil
import wave

import numpy as np
import pytest

from uwbnav.drivers.speech.render import RenderWorker, check_speech_wav, wav_stats
from uwbnav.drivers.speech.tones import FADE_S, TONE_NAMES, write_all_tones
from uwbnav.errors import SpeechError

PHRASES = [
    ("en", "en", "Turn left, then go straight for five metres."),
    ("vi", "vi", "Rẽ trái, rồi đi thẳng năm mét."),
]

pytestmark = pytest.mark.audio


def need_engine(engine: str) -> None:
    """Skip only when the system part the engine drives is absent (pyttsx3 itself is a dependency)."""
    if engine == "espeak-ng" and shutil.which("espeak-ng") is None:
        pytest.skip("the espeak-ng program is not installed (apt install espeak-ng)")
    if engine == "pyttsx3" and not (
        ctypes.util.find_library("espeak-ng") or ctypes.util.find_library("espeak")
    ):
        pytest.skip("libespeak-ng.so.1 is not installed (apt install libespeak-ng1)")


@pytest.mark.parametrize("engine", ["pyttsx3", "espeak-ng"])
@pytest.mark.parametrize(("lang", "voice", "text"), PHRASES, ids=[p[0] for p in PHRASES])
def test_renders_audible_speech_of_plausible_length(tmp_path, engine, lang, voice, text):
    need_engine(engine)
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
    need_engine("pyttsx3")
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


def test_one_engine_renders_each_phrase_itself_not_the_one_before(tmp_path):
    """pyttsx3 is known to speak one behind (pyttsx3 2.99 on Linux): each file must hold its own phrase."""
    need_engine("pyttsx3")
    short, long = "Stop.", "Turn left, then go straight for five metres to the meeting table by the window."
    worker = RenderWorker(tmp_path, engines=("pyttsx3",))
    try:
        durations = [
            check_speech_wav(worker.submit(text, "en").result(timeout=30)).duration_s
            for text in (short, long, short)
        ]
    finally:
        worker.close()
    assert worker.engine_name == "pyttsx3" and worker.rendered == 2 and worker.cache_hits == 1
    assert durations[1] > 3 * durations[0] and durations[2] == durations[0]


def test_unknown_voice_is_an_error_not_the_default_voice(tmp_path):
    need_engine("pyttsx3")
    worker = RenderWorker(tmp_path, engines=("pyttsx3",))
    try:
        with pytest.raises(SpeechError, match="no voice 'vietnamse'"):
            worker.submit("Đi thẳng", "vietnamse").result(timeout=30)
        assert check_speech_wav(worker.submit("Đi thẳng", "vi-vn-x-south").result(timeout=30))
    finally:
        worker.close()
    assert not any(p.name.startswith("vietnamse") for p in tmp_path.iterdir())


def test_generated_tones_are_short_audible_and_faded(tmp_path):
    paths = write_all_tones(tmp_path)
    assert set(paths) == set(TONE_NAMES) >= {"ready", "confirm", "alert", "arrived", "notify"}
    for name, path in paths.items():
        st = wav_stats(path)
        assert 0.05 <= st.duration_s <= 0.6, (name, st)
        assert st.peak > 5000, (name, st)
        with wave.open(str(path), "rb") as w:
            assert (w.getnchannels(), w.getsampwidth()) == (1, 2)
            x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(float)
        # 5 ms fades: the first and last samples start from silence (no click), full level later
        edge = int(FADE_S * st.rate_hz)
        assert abs(x[0]) < 0.02 * st.peak and abs(x[-1]) < 0.02 * st.peak, name
        assert np.max(np.abs(x[: edge // 4])) < 0.4 * st.peak, name
        assert np.max(np.abs(x[-(edge // 4) :])) < 0.4 * st.peak, name
