"""The ``sim`` backend: how the simulator plugs into the daemon from above.

The daemon does not import the simulator. This package announces :data:`BACKEND` through the
``uwbnav.backends`` entry point (``pyproject.toml``), and the daemon's wiring finds it by name when
a config says ``backend = "sim"``; :func:`register` does the same by hand (a test, an
uninstalled checkout). All three sections share one :class:`~uwbnav.sim.sources.SimSession` per
config; :func:`attach` wraps the App's speaker so the simulated person hears what is said and,
at ``[sim] speed`` ≠ 1, hands the App the session's clock.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from uwbnav.daemon.wiring import Backend, register_backend
from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.sim.sources import SimSession, make_sim_source


def _source(kind: str) -> Callable[[Any, Clock], RecordSource]:
    def make(cfg: Any, clock: Clock) -> RecordSource:
        return make_sim_source(cfg, kind, wall=clock)

    return make


def attach(cfg: Any, speaker: Any, clock: Callable[[], float]) -> tuple[Any, Callable[[], float]]:
    """``speaker`` with the simulated person listening in, and the clock the App should run on."""
    session = SimSession.for_config(cfg, wall=clock)
    return session.tap_speaker(speaker), (session.clock if float(cfg.sim.speed) != 1.0 else clock)


BACKEND = Backend(
    sources={kind: _source(kind) for kind in ("uwb", "imu", "buttons")},
    attach=attach,
    description="one simulated world: a person walking the map, the radio, the IMU and the buttons",
)


def register() -> None:
    """Register :data:`BACKEND` as ``sim`` (the entry point does this for an installed package)."""
    register_backend("sim", BACKEND)
