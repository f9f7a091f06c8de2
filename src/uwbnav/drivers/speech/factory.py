"""Choose a speech backend by name, as the config does (``[speech] kind = "aplay"``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uwbnav.errors import ConfigError

if TYPE_CHECKING:
    from uwbnav.drivers.speech.speaker import Speaker

SPEAKER_KINDS = ("aplay", "console", "recording")


def make_speaker(
    kind: str = "aplay",
    *,
    voices: Mapping[str, str] | None = None,
    cache_dir: Path,
    device: str | None = None,
    rate_wpm: int = 170,
    print_fn: Callable[[str], object] = print,
    **options: Any,
) -> Speaker:
    """Build a :class:`~uwbnav.drivers.speech.speaker.Speaker`; extra ``options`` go to the backend.

    ``aplay`` uses ``voices``, ``cache_dir``, ``device``, ``rate_wpm`` (and e.g. ``pre_tone``,
    ``player``); ``console`` uses ``print_fn``; ``recording`` ignores them all.
    Raises :class:`ConfigError` for an unknown kind.
    """
    if kind == "aplay":
        from uwbnav.drivers.speech.aplay import AplaySpeaker

        return AplaySpeaker(
            cache_dir=cache_dir,
            voices=voices or {"en": "en", "vi": "vi"},
            device=device,
            rate_wpm=rate_wpm,
            **options,
        )
    if kind == "console":
        from uwbnav.drivers.speech.console import ConsoleSpeaker

        return ConsoleSpeaker(print_fn=print_fn, **options)
    if kind == "recording":
        from uwbnav.drivers.speech.recording import RecordingSpeaker

        return RecordingSpeaker(**options)
    raise ConfigError(f"[speech] kind {kind!r} is not one of {', '.join(SPEAKER_KINDS)}")
