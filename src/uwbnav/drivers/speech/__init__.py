"""Speech and tones: the :class:`Speaker` sink interface and its backends.

``aplay`` (cached WAVs rendered by pyttsx3/espeak-ng, cancellable ``aplay`` children),
``console`` (prints) and ``recording`` (remembers; the fake for tests). See docs/devices.md.
"""

from uwbnav.drivers.speech.aplay import AplaySpeaker
from uwbnav.drivers.speech.console import ConsoleSpeaker
from uwbnav.drivers.speech.factory import SPEAKER_KINDS, make_speaker
from uwbnav.drivers.speech.queue import Utterance, UtteranceQueue
from uwbnav.drivers.speech.recording import RecordingSpeaker
from uwbnav.drivers.speech.speaker import Speaker
from uwbnav.drivers.speech.tones import TONE_NAMES

__all__ = [
    "SPEAKER_KINDS",
    "TONE_NAMES",
    "AplaySpeaker",
    "ConsoleSpeaker",
    "RecordingSpeaker",
    "Speaker",
    "Utterance",
    "UtteranceQueue",
    "make_speaker",
]
