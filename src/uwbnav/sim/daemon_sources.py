"""The entry points the daemon's wiring calls for ``backend = "sim"`` (see :mod:`uwbnav.sim.sources`).

``source(kind, cfg, clock)`` is the factory behind ``[uwb]``, ``[imu]`` and ``[buttons]``
``backend = "sim"``; all three share one :class:`~uwbnav.sim.sources.SimSession` per config.
``tap_speaker(cfg, speaker)`` must wrap the App's speaker when any backend is ``sim``: it is how
the simulated person hears what the daemon says.
"""

from __future__ import annotations

from typing import Any

from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.sim.sources import SimSession, make_sim_source


def source(kind: str, cfg: Any, clock: Clock) -> RecordSource:
    """The ``sim`` source of one kind (``uwb``, ``imu``, ``buttons``), timed on ``clock``."""
    return make_sim_source(cfg, kind, wall=clock)


def tap_speaker(cfg: Any, speaker: Any, clock: Clock | None = None) -> Any:
    """``speaker`` with the simulated person listening in (every ``say`` reaches them first)."""
    kw = {"wall": clock} if clock is not None else {}
    return SimSession.for_config(cfg, **kw).tap_speaker(speaker)


def session(cfg: Any) -> SimSession:
    """The shared session of a config (its ``clock`` is what the App should use at speed ≠ 1)."""
    return SimSession.for_config(cfg)
