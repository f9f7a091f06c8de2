"""The earcons: short tones generated as 16-bit mono WAV files (no audio assets in the repo).

Each tone is a list of (frequency_hz, duration_s) notes, a sine with 5 ms fades (no clicks,
docs/devices.md). They are distinct by contour so a user learns them without words (Wayfindr:
"use distinct alert sounds for different purposes"):

* ``notify``: one soft 60 ms blip played before each spoken instruction (speech is coming);
* ``ready``: rising two notes, the start-up beep;
* ``confirm``: one short 1 kHz note (a button press was taken; facing the right way);
* ``alert``: three fast high notes, before safety prompts (position lost, stop);
* ``arrived``: a rising three-note arpeggio.
"""

from __future__ import annotations

import math
import wave
from pathlib import Path

import numpy as np

SAMPLE_RATE_HZ = 22050  # espeak-ng's own rate: one format for every file aplay plays
FADE_S = 0.005
GAP_S = 0.03

#: name -> (notes, amplitude 0..1)
TONES: dict[str, tuple[tuple[tuple[float, float], ...], float]] = {
    "notify": (((1320.0, 0.06),), 0.3),
    "ready": (((660.0, 0.12), (880.0, 0.18)), 0.5),
    "confirm": (((1000.0, 0.12),), 0.5),
    "alert": (((1760.0, 0.08), (1760.0, 0.08), (1760.0, 0.08)), 0.6),
    "arrived": (((523.25, 0.12), (659.25, 0.12), (783.99, 0.25)), 0.5),
}
TONE_NAMES = tuple(TONES)


def tone_samples(name: str, rate_hz: int = SAMPLE_RATE_HZ) -> np.ndarray:
    """The int16 samples of a tone. Raises ``KeyError`` naming the known tones for an unknown one."""
    if name not in TONES:
        raise KeyError(f"unknown tone {name!r}; known: {', '.join(TONE_NAMES)}")
    notes, amplitude = TONES[name]
    parts: list[np.ndarray] = []
    fade_n = max(1, int(FADE_S * rate_hz))
    for i, (freq_hz, dur_s) in enumerate(notes):
        n = int(dur_s * rate_hz)
        t = np.arange(n) / rate_hz
        x = np.sin(2 * math.pi * freq_hz * t)
        env = np.ones(n)
        env[:fade_n] = np.linspace(0.0, 1.0, fade_n)
        env[-fade_n:] = np.linspace(1.0, 0.0, fade_n)
        parts.append(x * env)
        if i < len(notes) - 1:
            parts.append(np.zeros(int(GAP_S * rate_hz)))
    return (np.concatenate(parts) * amplitude * 32767).astype(np.int16)


def write_tone(path: Path, name: str, rate_hz: int = SAMPLE_RATE_HZ) -> Path:
    """Write one tone as a WAV file (atomically) and return its path."""
    samples = tone_samples(name, rate_hz)
    tmp = path.with_suffix(".tmp")
    with wave.open(str(tmp), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate_hz)
        w.writeframes(samples.astype("<i2").tobytes())
    tmp.replace(path)
    return path


def write_all_tones(directory: Path) -> dict[str, Path]:
    """Every tone into ``directory`` (created); name -> path."""
    directory.mkdir(parents=True, exist_ok=True)
    return {name: write_tone(directory / f"{name}.wav", name) for name in TONE_NAMES}
