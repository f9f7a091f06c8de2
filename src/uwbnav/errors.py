"""The exception tree: one root, each class also inheriting the matching builtin.

Every message is written for the person who has to fix the problem (often a Pi admin with a
terminal): it names the file, key, device or line involved and, where it helps, what to try.
The CLI maps ``ValueError`` subclasses (bad input) to exit code 2 and the rest to 1.
"""

from __future__ import annotations


class UwbnavError(Exception):
    """Root of every error uwbnav raises on purpose."""


class ConfigError(UwbnavError, ValueError):
    """A configuration file or option is missing, malformed or out of range."""


class MapError(UwbnavError, ValueError):
    """A map file (YAML, image, text grid or sidecar) cannot be used."""


class LogFormatError(UwbnavError, ValueError):
    """A range or session log line cannot be parsed."""


class AnchorError(UwbnavError, ValueError):
    """Anchor coordinates are missing, duplicated or unusable (too few, degenerate geometry)."""


class CalibrationError(UwbnavError, ValueError):
    """A calibration file is malformed or a calibration recording is unusable."""


class DeviceError(UwbnavError, OSError):
    """A hardware device cannot be opened, probed or read."""


class DeviceNotFound(DeviceError):
    """The configured device is not there (missing /dev node, wrong address, wrong chip id)."""


class UnsupportedError(UwbnavError, NotImplementedError):
    """A feature exists in the hardware but uwbnav deliberately does not drive it."""


class SpeechError(UwbnavError, RuntimeError):
    """The speech engine or audio player cannot be used."""


class PlanError(UwbnavError, RuntimeError):
    """The planner was asked something it cannot answer (a replan before any plan).

    An unreachable goal is not an error: the planner returns a result saying why
    (``PlanResult.reachable`` and ``note``) and guidance says so.
    """
