"""How long a phrase takes to say: measured from the WAVs the renderer makes, else a fitted model.

Guidance and the simulator both need the *airtime* of each prompt: a person can act on an
instruction only once it has been said, and the speaker plays one phrase at a time. The durations
come from the same renderer the speaker uses (espeak-ng, which pyttsx3 drives on Linux), at the
configured voice and rate, measured on the rendered WAV (lead-in and tail included, as they are
played) and cached:

* in memory per process, and
* in a JSON index in the cache directory (``durations.json``), keyed like the WAV cache
  (voice, rate, text), so a batch of simulated trips renders each phrase once per machine.

Where no TTS engine exists (a PC without espeak-ng), :class:`DurationModel` gives the duration
from the phrase's letters, words and punctuation pauses, scaled by 175 / rate. Its coefficients
were fitted by least squares to every catalog phrase rendered by espeak-ng 1.51 at 160 and
175 wpm (docs/devices.md "Speech timing"): English RMS error 0.12 s (worst 0.35 s, 12 %),
Vietnamese 0.11 s (worst 0.32 s, 18 %). ``tests/drivers/test_speech_durations.py`` compares the
model with real WAVs in both languages.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from uwbnav.drivers.speech.render import cache_name, wav_stats
from uwbnav.drivers.speech.tones import GAP_S, TONES

log = logging.getLogger(__name__)

#: espeak-ng's own default rate: the model's coefficients are for this rate
BASE_RATE_WPM = 175
#: starting a player (aplay) and the sound card: tens of ms per utterance on a Pi
PLAYER_LATENCY_S = 0.05
#: bound the JSON index: the fixed vocabulary is ~100 phrases per voice and rate
MAX_INDEX_ENTRIES = 5000
INDEX_NAME = "durations.json"

_WORD = re.compile(r"\w+")
_PAUSE = re.compile(r"[,.:;!?]")


@dataclass(frozen=True, slots=True)
class DurationModel:
    """Seconds to say a phrase at ``BASE_RATE_WPM``: ``a + b·letters + c·words + d·pauses``.

    Scaled by ``BASE_RATE_WPM / rate_wpm`` for other rates (espeak-ng stretches pauses with
    the rate too, which a plain scale captures to within the fit's error).
    """

    a_s: float
    per_letter_s: float
    per_word_s: float
    per_pause_s: float

    def duration_s(self, text: str, rate_wpm: int = BASE_RATE_WPM) -> float:
        """The modelled airtime of ``text`` (never below 0.3 s: even "Stop." takes that)."""
        letters = sum(ch.isalnum() for ch in text)
        words = len(_WORD.findall(text))
        pauses = len(_PAUSE.findall(text))
        base = self.a_s + self.per_letter_s * letters + self.per_word_s * words + self.per_pause_s * pauses
        return max(0.3, base * BASE_RATE_WPM / max(1, rate_wpm))


#: fitted to espeak-ng 1.51 renderings of every catalog phrase at 160 and 175 wpm (see module doc)
MODELS: dict[str, DurationModel] = {
    "en": DurationModel(a_s=-0.0872, per_letter_s=0.0588, per_word_s=0.0112, per_pause_s=0.4754),
    "vi": DurationModel(a_s=0.1368, per_letter_s=0.0125, per_word_s=0.1639, per_pause_s=0.2946),
}


def model_for(lang: str) -> DurationModel:
    """The fitted model of a language (English's for a language without its own fit)."""
    return MODELS.get(lang.split("-", 1)[0], MODELS["en"])


def tone_duration_s(name: str) -> float:
    """Length of one of the earcons (:mod:`uwbnav.drivers.speech.tones`)."""
    notes, _ = TONES[name]
    return sum(d for _, d in notes) + GAP_S * (len(notes) - 1)


class PhraseDurations:
    """Airtime of phrases for one voice and rate: measured WAVs where an engine exists, else the model.

    :param lang: catalog language (picks the model when nothing can be measured).
    :param voice: espeak-ng voice; empty: the language code.
    :param rate_wpm: the configured speaking rate.
    :param cache_dir: where the JSON index (and, for the live speaker, the WAVs) live; ``None``:
        memory only.
    :param measure: render phrases to measure them (``False``: the model only, e.g. in unit tests
        that must not depend on the machine).
    """

    _lock = threading.Lock()
    #: per-process memory shared by every instance: (voice, rate, text, measured) -> seconds
    _memo: ClassVar[dict[tuple[str, int, str, bool], float]] = {}

    def __init__(
        self,
        lang: str = "en",
        *,
        voice: str = "",
        rate_wpm: int = 160,
        cache_dir: Path | None = None,
        measure: bool = True,
    ) -> None:
        self.lang = lang
        self.voice = voice or lang
        self.rate_wpm = int(rate_wpm)
        self.cache_dir = cache_dir
        self.model = model_for(lang)
        self._exe = shutil.which("espeak-ng") if measure else None
        self.source = "espeak-ng" if self._exe else "model"
        self._index: dict[str, float] | None = None
        self.measured = 0
        self.modelled = 0

    def duration_s(self, text: str) -> float:
        """Seconds the speaker takes to say ``text`` (player latency not included)."""
        key = (self.voice, self.rate_wpm, text, self._exe is not None)
        got = self._memo.get(key)
        if got is not None:
            return got
        d = self._lookup_or_measure(text)
        if d is None:
            self.modelled += 1
            d = self.model.duration_s(text, self.rate_wpm)
        with self._lock:
            self._memo[key] = d
        return d

    # -- measuring ------------------------------------------------------------------------------
    def _index_path(self) -> Path | None:
        return None if self.cache_dir is None else self.cache_dir / INDEX_NAME

    def _load_index(self) -> dict[str, float]:
        if self._index is None:
            self._index = {}
            path = self._index_path()
            if path is not None and path.is_file():
                try:
                    raw = json.loads(path.read_text(encoding="utf-8"))
                    if isinstance(raw, dict):
                        self._index = {
                            str(k): float(v)
                            for k, v in raw.items()
                            if isinstance(v, int | float) and 0.0 < float(v) < 60.0
                        }
                except (OSError, ValueError) as exc:
                    log.warning("%s: unreadable speech-duration index (%s); measuring afresh", path, exc)
        return self._index

    def _lookup_or_measure(self, text: str) -> float | None:
        name = cache_name(self.voice, self.rate_wpm, text)
        index = self._load_index()
        if name in index:
            return index[name]
        if self.cache_dir is not None:
            wav = self.cache_dir / name
            if wav.is_file():  # the live speaker rendered it already
                with contextlib.suppress(Exception):
                    return self._remember(name, wav_stats(wav).duration_s)
        if self._exe is None:
            return None
        try:
            with tempfile.TemporaryDirectory(prefix="uwbnav-dur-") as tmp:
                out = Path(tmp) / "p.wav"
                proc = subprocess.run(
                    [self._exe, "-v", self.voice, "-s", str(self.rate_wpm), "-w", str(out), "--", text],
                    capture_output=True,
                    timeout=20.0,
                    check=False,
                )
                if proc.returncode != 0 or not out.is_file():
                    raise OSError(proc.stderr.decode(errors="replace").strip()[:200] or "no output")
                d = wav_stats(out).duration_s
        except Exception as exc:  # any engine failure means "use the model", said once
            log.warning("espeak-ng could not time %r (%s); using the duration model", text, exc)
            self._exe = None
            self.source = "model"
            return None
        self.measured += 1
        return self._remember(name, d)

    def _remember(self, name: str, d: float) -> float:
        index = self._load_index()
        index[name] = d
        path = self._index_path()
        if path is not None and len(index) <= MAX_INDEX_ENTRIES:
            # merge with what other processes (parallel trial workers) wrote meanwhile
            with contextlib.suppress(OSError, ValueError):
                path.parent.mkdir(parents=True, exist_ok=True)
                merged: dict[str, float] = {}
                if path.is_file():
                    with contextlib.suppress(ValueError):
                        raw = json.loads(path.read_text(encoding="utf-8"))
                        if isinstance(raw, dict):
                            merged.update(raw)
                merged.update(index)
                fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".durations.", suffix=".tmp")
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    json.dump(merged, fh)
                os.replace(tmp, path)
        return d


def default_cache_dir() -> Path:
    """Where the simulator keeps its duration index: ``$XDG_CACHE_HOME/uwbnav`` (or ``~/.cache``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "uwbnav"
