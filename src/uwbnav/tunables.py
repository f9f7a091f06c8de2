"""Declaring a tunable once: default, unit, bounds and the reason for the default.

Every ``*Params`` dataclass (positioning, planning, guidance, the simulator) declares its fields
with :func:`tunable`; the config loader reads the metadata to validate TOML values and
docs/config.md is generated from it, so a number, its unit and its rationale live in one place.
"""

from __future__ import annotations

import math
from dataclasses import field, fields
from typing import Any

from uwbnav.errors import ConfigError


def tunable(default: Any, unit: str, lo: float, hi: float, doc: str) -> Any:
    """A dataclass field with its unit, inclusive bounds ``[lo, hi]`` and the reason for its default.

    For a sequence-valued field the bounds apply to each element.
    """
    return field(default=default, metadata={"unit": unit, "min": lo, "max": hi, "doc": doc})


def check_bounds(params: Any, section: str, *, skip: tuple[str, ...] = ()) -> None:
    """Raise :class:`ConfigError` naming ``section.key`` for a non-numeric or out-of-range field.

    ``skip`` names fields the caller validates itself (sequences, cross-field rules).
    """
    for f in fields(params):
        if f.name in skip or "min" not in f.metadata:
            continue
        v = getattr(params, f.name)
        lo, hi, unit = f.metadata["min"], f.metadata["max"], f.metadata["unit"]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or not lo <= v <= hi:
            raise ConfigError(f"{section}.{f.name} must be a number in [{lo}, {hi}] {unit}, got {v!r}")
