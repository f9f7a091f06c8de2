"""Phrase → WAV rendering with a cache on disk, in one dedicated worker thread.

pyttsx3 cannot interrupt an utterance and misbehaves when driven repeatedly or from several
threads on a Pi (docs/devices.md), so it is used only to *render*: ``save_to_file`` +
``runAndWait`` in one thread that owns the engine. If pyttsx3 cannot start, the worker falls
back to the ``espeak-ng -w`` command line (same voices, same output format); if that fails too,
rendering raises :class:`~uwbnav.errors.SpeechError` and the speaker goes tones-only.

Files are named by a hash of (voice, rate, text) in the cache directory, so a phrase rendered on
one boot is reused on the next. A rendered file is checked (long enough, not silent) before it
is moved into place; a broken file is never cached.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import logging
import queue
import shutil
import subprocess
import sys
import threading
import time
import wave
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.errors import SpeechError

log = logging.getLogger(__name__)

ENGINES = ("pyttsx3", "espeak-ng")
#: shorter than any real word; a file this short is a failed synthesis
MIN_SPEECH_S = 0.15
#: RMS of int16 samples below which a file is considered silent (speech is ~1000-5000)
SILENCE_RMS = 50.0
CLI_TIMEOUT_S = 20.0
#: how long a pyttsx3 render may still be writing its file after ``runAndWait`` returned
WRITE_WAIT_S = 3.0
WAV_HEADER_BYTES = 44


def cache_name(voice: str, rate_wpm: int, text: str) -> str:
    """File name of a phrase in the cache: a stable hash of everything that changes the audio."""
    digest = hashlib.sha256(f"{voice}\x00{rate_wpm}\x00{text}".encode()).hexdigest()[:24]
    return f"{voice.replace('/', '_')}-{rate_wpm}-{digest}.wav"


@dataclass(frozen=True, slots=True)
class WavStats:
    """What a WAV file holds: duration, sample rate and loudness (int16 RMS and peak)."""

    duration_s: float
    rate_hz: int
    rms: float
    peak: int


def wav_stats(path: Path) -> WavStats:
    """Read a 16-bit PCM WAV and measure it. Raises :class:`SpeechError` if it is not one."""
    try:
        with wave.open(str(path), "rb") as w:
            if w.getsampwidth() != 2:
                raise SpeechError(f"{path}: {8 * w.getsampwidth()}-bit audio, expected 16-bit")
            rate = w.getframerate()
            frames = w.readframes(w.getnframes())
            channels = w.getnchannels()
    except (wave.Error, EOFError, OSError) as exc:
        raise SpeechError(f"{path}: not a readable WAV file: {exc}") from exc
    x = np.frombuffer(frames, dtype="<i2").astype(np.float64)
    n = len(x) // max(1, channels)
    rms = float(np.sqrt(np.mean(x * x))) if len(x) else 0.0
    peak = int(np.max(np.abs(x))) if len(x) else 0
    return WavStats(duration_s=n / rate if rate else 0.0, rate_hz=rate, rms=rms, peak=peak)


def check_speech_wav(path: Path) -> WavStats:
    """A rendered phrase must be long enough and audible; :class:`SpeechError` otherwise."""
    st = wav_stats(path)
    if st.duration_s < MIN_SPEECH_S:
        raise SpeechError(f"{path}: only {st.duration_s:.3f} s of audio")
    if st.rms < SILENCE_RMS:
        raise SpeechError(f"{path}: silent (RMS {st.rms:.1f})")
    return st


class _DropLine:
    """A stdout wrapper that swallows one exact line (pyttsx3 prints "Audio saved to …" from espeak's
    callback thread, so filtering by thread does not work) and passes everything else through."""

    def __init__(self, target: Any, line: str) -> None:
        self._target = target
        self._line = line
        self._dropped = False

    def write(self, s: str) -> int:
        if s == self._line:
            self._dropped = True
            return len(s)
        if self._dropped and s == "\n":
            self._dropped = False
            return len(s)
        return self._target.write(s)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._target, name)


def _voice_names(voices: Any) -> set[str]:
    """Every spelling espeak-ng accepts for the installed voices: ``gmw/en``, ``en``, ``en-gb``, ..."""
    names: set[str] = set()
    for v in voices or ():
        vid = str(getattr(v, "id", "")).lower()
        names.update({vid, vid.rsplit("/", 1)[-1], str(getattr(v, "name", "")).lower()})
        names.update(str(lang).lower() for lang in getattr(v, "languages", None) or ())
    names.discard("")
    return names


class _Pyttsx3:
    name = "pyttsx3"

    def __init__(self) -> None:
        import pyttsx3  # TTS library: imported only in the render thread that owns the engine

        self.engine = pyttsx3.init()
        try:
            self.known_voices = _voice_names(self.engine.getProperty("voices"))
        except Exception:  # a driver that cannot list voices: skip the check rather than the engine
            self.known_voices = set()

    def render(self, text: str, voice: str, rate_wpm: int, out: Path) -> None:
        # pyttsx3 ignores a voice espeak does not know and speaks with the previous one: Vietnamese
        # text read by the English voice, with no error. Refuse instead (the CLI then says why).
        base = voice.split("+", 1)[0].lower()
        if self.known_voices and base not in self.known_voices:
            raise SpeechError(f"pyttsx3 has no voice {voice!r} (`espeak-ng --voices` lists them)")
        self.engine.setProperty("voice", voice)
        self.engine.setProperty("rate", rate_wpm)
        old = sys.stdout
        sys.stdout = _DropLine(old, f"Audio saved to {out}")
        try:
            self.engine.save_to_file(text, str(out))
            self.engine.runAndWait()
        finally:
            if isinstance(sys.stdout, _DropLine):
                sys.stdout = old
        _wait_written(out)


def _wait_written(path: Path) -> None:
    """Wait until espeak's callback has finished writing ``path`` (or ``WRITE_WAIT_S`` passed).

    On a loaded machine pyttsx3's ``runAndWait`` returns before the callback thread has written
    the audio: the file is there but empty. It is done once it holds more than a header and
    stops growing.
    """
    deadline = time.monotonic() + WRITE_WAIT_S
    last = -1
    while time.monotonic() < deadline:
        try:
            size = path.stat().st_size
        except FileNotFoundError:
            size = -1
        if size > WAV_HEADER_BYTES and size == last:
            return
        last = size
        time.sleep(0.02)


class _EspeakCli:
    name = "espeak-ng"

    def __init__(self) -> None:
        exe = shutil.which("espeak-ng")
        if exe is None:
            raise SpeechError("espeak-ng is not installed (apt install espeak-ng)")
        self.exe = exe

    def render(self, text: str, voice: str, rate_wpm: int, out: Path) -> None:
        proc = subprocess.run(
            [self.exe, "-v", voice, "-s", str(rate_wpm), "-w", str(out), "--", text],
            capture_output=True,
            text=True,
            timeout=CLI_TIMEOUT_S,
            check=False,
        )
        if proc.returncode != 0:
            raise SpeechError(f"espeak-ng -v {voice} failed ({proc.returncode}): {proc.stderr.strip()[:200]}")


_ENGINE_CLASSES: dict[str, Callable[[], Any]] = {"pyttsx3": _Pyttsx3, "espeak-ng": _EspeakCli}


class RenderWorker:
    """One daemon thread that owns the TTS engine and renders phrases into the cache.

    ``submit`` returns a :class:`concurrent.futures.Future` of the WAV path. Engines are tried in
    order when the thread starts; :attr:`engine_name` is the one in use, :attr:`engine_errors`
    says why the others were skipped. A daemon thread (not an executor) so that a TTS call that
    never returns (pyttsx3 #126) cannot hold up interpreter exit.
    """

    def __init__(self, cache_dir: Path, *, rate_wpm: int = 170, engines: Sequence[str] = ENGINES) -> None:
        unknown = [e for e in engines if e not in _ENGINE_CLASSES]
        if unknown:
            raise SpeechError(f"unknown TTS engine(s) {unknown}; known: {', '.join(_ENGINE_CLASSES)}")
        self.cache_dir = cache_dir
        self.rate_wpm = rate_wpm
        self.engines = tuple(engines)
        self.engine_name: str | None = None
        self.engine_errors: dict[str, str] = {}
        self.ready = threading.Event()
        self.rendered = 0
        self.cache_hits = 0
        self._backup: Any | None = None
        self._jobs: queue.Queue[tuple[str, str, concurrent.futures.Future[Path]] | None] = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="uwbnav-tts", daemon=True)
        self._thread.start()

    def path_for(self, text: str, voice: str) -> Path:
        return self.cache_dir / cache_name(voice, self.rate_wpm, text)

    def cached(self, text: str, voice: str) -> Path | None:
        """The cached file of a phrase, if it exists (cheap: safe on the loop)."""
        p = self.path_for(text, voice)
        return p if p.is_file() else None

    def submit(self, text: str, voice: str) -> concurrent.futures.Future[Path]:
        fut: concurrent.futures.Future[Path] = concurrent.futures.Future()
        self._jobs.put((text, voice, fut))
        return fut

    def close(self) -> None:
        self._jobs.put(None)

    def _start_engine(self) -> Any | None:
        for name in self.engines:
            try:
                engine = _ENGINE_CLASSES[name]()
            except Exception as exc:  # any import/ctypes/runtime failure means "not this engine"
                self.engine_errors[name] = f"{type(exc).__name__}: {exc}"
                continue
            self.engine_name = name
            return engine
        return None

    def _run(self) -> None:
        engine = self._start_engine()
        self.ready.set()
        while True:
            job = self._jobs.get()
            if job is None:
                return
            text, voice, fut = job
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(self._render(engine, text, voice))
            except Exception as exc:
                fut.set_exception(exc)

    def _backup_engine(self, engine: Any) -> Any | None:
        """The CLI engine, when the one that just failed was pyttsx3 and the CLI is allowed."""
        if engine.name == "espeak-ng" or "espeak-ng" not in self.engines:
            return None
        if self._backup is None:
            try:
                self._backup = _EspeakCli()
            except SpeechError:
                return None
        return self._backup

    def _render(self, engine: Any, text: str, voice: str) -> Path:
        out = self.path_for(text, voice)
        if out.is_file():
            self.cache_hits += 1
            return out
        if engine is None:
            why = "; ".join(f"{k}: {v}" for k, v in self.engine_errors.items())
            raise SpeechError(f"no TTS engine could start ({why})")
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.stem}.{threading.get_ident()}.tmp.wav")
        try:
            try:
                engine.render(text, voice, self.rate_wpm, tmp)
                check_speech_wav(tmp)
            except Exception as exc:
                backup = self._backup_engine(engine)
                if backup is None:
                    raise
                log.warning("%s failed on %r (%s); retrying with %s", engine.name, text, exc, backup.name)
                backup.render(text, voice, self.rate_wpm, tmp)
                check_speech_wav(tmp)
            tmp.replace(out)
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        self.rendered += 1
        return out
