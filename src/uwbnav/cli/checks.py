"""Range checks for command-line options, the way the config checks its keys.

Every check raises :class:`~uwbnav.errors.ConfigError` (a ``ValueError``: exit 2) whose one-line
message names the option and the value, e.g. ``--seed -5: must be 0 .. 2147483647``. Parsing is
left to argparse (``type=int``); these run in the command's ``run`` so the error is one line,
not argparse's usage block. ``locate`` and ``calibrate`` use them too.
"""

from __future__ import annotations

import math
from pathlib import Path

from uwbnav.errors import ConfigError

#: Seeds: what the config's ``sim.seed`` accepts (numpy and ``random`` take any of these).
SEED_MAX = 2**31 - 1
#: Map coordinates on the command line: a building, not a continent (same as the map loader).
COORD_MAX_M = 100_000.0


def in_range(
    option: str, value: float | int, lo: float | int | None, hi: float | int | None, unit: str = ""
) -> None:
    """Raise unless ``lo <= value <= hi`` (either bound may be None) and ``value`` is finite."""
    u = f" {unit}" if unit else ""
    shown = f"{option} {value}"
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{shown}: must be a finite number{u}")
    if lo is not None and hi is not None and not lo <= value <= hi:
        raise ConfigError(f"{shown}: must be {lo} .. {hi}{u}")
    if lo is not None and value < lo:
        raise ConfigError(f"{shown}: must be at least {lo}{u}")
    if hi is not None and value > hi:
        raise ConfigError(f"{shown}: must be at most {hi}{u}")


def seed(option: str, value: int) -> None:
    """A random seed: ``0 .. 2**31 - 1``."""
    in_range(option, value, 0, SEED_MAX)


def xy(option: str, text: str) -> tuple[float, float]:
    """``"1.5,2"`` → ``(1.5, 2.0)``: two finite numbers within ±``COORD_MAX_M`` metres."""
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"{option}: expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"{option}: coordinates must be finite, got {text!r}")
    if abs(x) > COORD_MAX_M or abs(y) > COORD_MAX_M:
        raise ConfigError(f"{option} {text}: coordinates must be within ±{COORD_MAX_M:g} m")
    return x, y


def output_file(option: str, path: str | Path) -> Path:
    """A file to write: its folder must exist and the path must not be a folder."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{option} {p}: is a folder, expected a file name")
    if not parent.is_dir():
        raise ConfigError(f"{option} {p}: folder {parent} does not exist")
    return p


def output_dir(option: str, path: str | Path) -> Path:
    """A folder to write into: created if its parent exists, refused if it is a file."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option} {p}: is a file, expected a folder")
    if not p.exists() and not (p.parent if str(p.parent) else Path(".")).is_dir():
        raise ConfigError(f"{option} {p}: folder {p.parent} does not exist")
    return p
