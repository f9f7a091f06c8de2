"""The real speaker: cached WAVs played as cancellable ``aplay`` subprocesses.

At :meth:`~uwbnav.drivers.speech.speaker.Speaker.start` the tones are generated and every
prerendered catalog phrase is rendered (or found in the cache) by the
:class:`~uwbnav.drivers.speech.render.RenderWorker` thread; the loop only awaits futures. Text
that was not prerendered (a destination name added at run time, a distance) is rendered on
demand by the same worker, then played. Playing is ``aplay -q [-D device] file.wav`` as a child
process: cutting an utterance is SIGTERM (SIGKILL after 0.2 s).

Degradation, never a crash: no TTS engine → ``"tones-only"`` (each spoken item becomes the tone
of its priority, logged once); the player missing or failing three times in a row →
``"silent"`` (tried again with every utterance, so a USB sound card plugged in later works).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import shutil
import signal
from collections.abc import Mapping, Sequence
from pathlib import Path

from uwbnav.drivers.speech.queue import DEFAULT_MAX_LEN
from uwbnav.drivers.speech.render import ENGINES, RenderWorker
from uwbnav.drivers.speech.speaker import PRIORITY_TONE, STOP_GRACE_S, Speaker
from uwbnav.drivers.speech.tones import write_all_tones
from uwbnav.errors import SpeechError
from uwbnav.records import Say

log = logging.getLogger(__name__)

#: the player failing this often in a row means "no audio", not a hiccup
SILENT_AFTER_FAILURES = 3
#: a first-boot render of one phrase takes ~10-100 ms; a minute means the engine hangs (pyttsx3 #126)
RENDER_TIMEOUT_S = 30.0


class AplaySpeaker(Speaker):
    """Speech and tones through ALSA.

    :param cache_dir: where the WAVs live (the service's CacheDirectory); created if missing.
    :param voices: language code -> espeak-ng voice (``{"en": "en", "vi": "vi"}``); a language
        not listed is passed to espeak-ng as the voice name.
    :param device: ALSA device for ``-D`` (``plughw:CARD=Headphones,DEV=0``); ``None`` = default.
    :param rate_wpm: speaking rate.
    :param player: the player command before the options and file (tests point it elsewhere).
    :param engines: TTS engines to try, in order.
    """

    kind = "aplay"

    def __init__(
        self,
        *,
        cache_dir: Path,
        voices: Mapping[str, str] | None = None,
        device: str | None = None,
        rate_wpm: int = 170,
        player: Sequence[str] = ("aplay", "-q"),
        engines: Sequence[str] = ENGINES,
        pre_tone: bool = True,
        max_queue: int = DEFAULT_MAX_LEN,
        render_timeout_s: float = RENDER_TIMEOUT_S,
    ) -> None:
        super().__init__(pre_tone=pre_tone, max_queue=max_queue)
        if not player:
            raise SpeechError("player command is empty")
        if not 80 <= rate_wpm <= 450:
            raise SpeechError(f"rate_wpm {rate_wpm} is outside espeak-ng's useful 80..450 words per minute")
        self.cache_dir = Path(cache_dir)
        self.voices = dict(voices or {"en": "en", "vi": "vi"})
        self.device = device
        self.rate_wpm = rate_wpm
        self.player = tuple(player)
        self.engines = tuple(engines)
        self.render_timeout_s = render_timeout_s
        self.tone_paths: dict[str, Path] = {}
        self.render_failures: dict[str, str] = {}
        self._worker: RenderWorker | None = None
        self._player_failures = 0
        self._player_missing = False
        self._tts_error = ""
        self._last_render_error = ""
        self._procs: set[asyncio.subprocess.Process] = set()

    # -- health ---------------------------------------------------------------------------------
    def _update_health(self) -> None:
        if self.health.state == "closed":
            return
        if self._player_missing or self._player_failures >= SILENT_AFTER_FAILURES:
            state, detail = "silent", self._player_detail
        elif not self._speech_ok:
            state, detail = "tones-only", self._tts_error
        else:
            state, detail = "ok", f"{self._worker.engine_name if self._worker else '?'} → {self.player[0]}"
        if state != self.health.state:
            (log.info if state == "ok" else log.warning)("speech %s: %s", state, detail)
        self.health.state, self.health.detail = state, detail

    _player_detail = ""

    def voice_for(self, lang: str) -> str:
        return self.voices.get(lang, lang)

    # -- start ----------------------------------------------------------------------------------
    async def _prepare(self) -> None:
        exe = shutil.which(self.player[0])
        if exe is None:
            self._player_missing = True
            self._player_detail = f"audio player {self.player[0]!r} not found (apt install alsa-utils)"
        try:
            self.cache_dir.mkdir(parents=True, exist_ok=True)
            self.tone_paths = await asyncio.to_thread(write_all_tones, self.cache_dir / "tones")
        except OSError as exc:
            self._player_missing = True
            self._player_detail = f"cannot write to cache dir {self.cache_dir}: {exc}"
            self._update_health()
            return
        self._worker = RenderWorker(self.cache_dir, rate_wpm=self.rate_wpm, engines=self.engines)
        started = await asyncio.to_thread(self._worker.ready.wait, self.render_timeout_s)
        if not started and "espeak-ng" in self.engines and self.engines[0] != "espeak-ng":
            # the engine hangs in its constructor (pyttsx3 #126); leave that thread, use the CLI
            log.warning("TTS engine did not start within %.0f s; using espeak-ng", self.render_timeout_s)
            self._worker.close()
            self._worker = RenderWorker(self.cache_dir, rate_wpm=self.rate_wpm, engines=("espeak-ng",))
            await asyncio.to_thread(self._worker.ready.wait, self.render_timeout_s)
        if self._worker.engine_name is None:
            errors = "; ".join(f"{k}: {v}" for k, v in self._worker.engine_errors.items())
            self._go_tones_only(f"no TTS engine: {errors or 'none started in time'}")
        else:
            rendered = 0
            for _key, text, lang in self._phrases:
                if self._speech_ok and await self._render(text, lang) is not None:
                    rendered += 1
            if self._phrases and rendered == 0 and self._speech_ok:
                # nothing of the catalog can be said (wrong voice, broken espeak-ng data): say so
                # once and use tones, instead of failing quietly on every instruction
                self._go_tones_only(f"no phrase could be rendered: {self._last_render_error}")
        self._update_health()

    def _go_tones_only(self, why: str) -> None:
        self._speech_ok = False  # _update_health logs the change once
        self._tts_error = why
        self._update_health()

    async def _render(self, text: str, lang: str) -> Path | None:
        """The WAV of a phrase, rendering it in the worker if needed; ``None`` if it cannot be."""
        worker = self._worker
        if worker is None:
            return None
        voice = self.voice_for(lang)
        path = worker.cached(text, voice)
        if path is not None:
            worker.cache_hits += 1
            return path
        fut = worker.submit(text, voice)
        try:
            return await asyncio.wait_for(asyncio.wrap_future(fut), self.render_timeout_s)
        except TimeoutError:
            # the engine hangs in its thread; abandon that thread and carry on with the CLI
            log.warning(
                "TTS render of %r took over %.0f s; switching to espeak-ng", text, self.render_timeout_s
            )
            worker.close()
            if "espeak-ng" in self.engines and worker.engine_name != "espeak-ng":
                self._worker = RenderWorker(self.cache_dir, rate_wpm=self.rate_wpm, engines=("espeak-ng",))
            else:
                self._go_tones_only(f"TTS engine hangs rendering {text!r}")
            return None
        except Exception as exc:
            self.render_failures[f"{voice}:{text}"] = str(exc)
            self._last_render_error = str(exc)
            self.health.count("render_errors")
            log.warning("cannot render %r with voice %s: %s", text, voice, exc)
            return None

    # -- playing --------------------------------------------------------------------------------
    async def _run_player(self, path: Path) -> None:
        if self._player_missing:
            return
        cmd = [*self.player, *(["-D", self.device] if self.device else []), str(path)]
        try:
            proc = await asyncio.create_subprocess_exec(
                *cmd,
                stdin=asyncio.subprocess.DEVNULL,
                stdout=asyncio.subprocess.DEVNULL,
                stderr=asyncio.subprocess.PIPE,
                start_new_session=True,  # its own process group: a cut reaches any child it spawned
            )
        except OSError as exc:
            self._player_failed(f"cannot run {self.player[0]}: {exc}")
            return
        self._procs.add(proc)
        try:
            _out, err = await proc.communicate()
        except asyncio.CancelledError:
            await self._kill(proc)
            raise
        finally:
            self._procs.discard(proc)
        if proc.returncode != 0:
            msg = err.decode(errors="replace").strip().splitlines()
            self._player_failed(
                f"{self.player[0]} exited {proc.returncode}: {msg[-1] if msg else 'no message'}"
            )
            return
        if self._player_failures:
            self._player_failures = 0
            self._update_health()

    async def _kill(self, proc: asyncio.subprocess.Process) -> None:
        if proc.returncode is not None:
            return
        self._signal(proc, signal.SIGTERM)
        try:
            await asyncio.wait_for(proc.wait(), STOP_GRACE_S)
        except TimeoutError:
            self._signal(proc, signal.SIGKILL)
            await proc.wait()
        # drain stderr to EOF so the pipe transport closes now, not in a finaliser after the loop is gone
        if proc.stderr is not None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(proc.stderr.read(), STOP_GRACE_S)

    @staticmethod
    def _signal(proc: asyncio.subprocess.Process, sig: int) -> None:
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            with contextlib.suppress(ProcessLookupError):
                proc.send_signal(sig)

    def _player_failed(self, why: str) -> None:
        self._player_failures += 1
        self.health.count("player_errors")
        self._player_detail = why
        self._update_health()

    async def _play_tone(self, name: str) -> None:
        path = self.tone_paths.get(name)
        if path is not None:
            await self._run_player(path)

    async def _play_say(self, say: Say, lang: str) -> None:
        path = await self._render(say.text, lang)
        if path is None:
            self.health.count("spoken_as_tone")
            if not self.pre_tone:  # with a pre-tone the user already heard that something changed
                await self._play_tone(PRIORITY_TONE[say.priority])
            return
        await self._run_player(path)

    async def _shutdown(self) -> None:
        for proc in list(self._procs):
            await self._kill(proc)
        if self._worker is not None:
            self._worker.close()
