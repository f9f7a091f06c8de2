"""SIGHUP: reload the map and the parts of the config that can change under a running trip.

The daemon convention (and ``systemctl reload uwbnav``): SIGHUP re-reads; it never stops the
daemon. On SIGHUP the App (docs/daemon.md):

1. re-reads the map files now (no waiting for the poll) and, if their contents changed, hands
   the new map to ``Navigator.reload_map`` exactly as the map watcher does (a ``map`` line in the
   session log, so replay repeats it); a bad map is rejected and the old one kept;
2. re-reads the config file. A config that does not load is rejected as a whole (one journal
   line naming the file and key) and the running one kept. Otherwise each changed key is either
   applied at once (:data:`LIVE_KEYS`: nothing the Navigator computes depends on them, so replay
   stays exact) or named in the journal as needing a restart.

Everything else needs a restart on purpose: the Navigator's tunables, the language, the
backends and the devices are built once, and changing them mid-trip would make the session log
no longer replay to what the helmet said.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uwbnav.errors import UwbnavError

log = logging.getLogger(__name__)

#: ``section.key`` values the running daemon takes over on SIGHUP. None of them reaches the
#: Navigator: they are disk use, polling and source-silence periods.
LIVE_KEYS = (
    "log.max_file_mb",
    "log.max_total_mb",
    "map.watch_interval_s",
    "uwb.stale_after_s",
    "imu.stale_after_s",
)


@dataclass
class ConfigReload:
    """What a SIGHUP found in the config file."""

    error: str = ""  # the config did not load: nothing applied
    applied: dict[str, tuple[Any, Any]] = field(default_factory=dict)  # key -> (old, new)
    restart: dict[str, tuple[Any, Any]] = field(default_factory=dict)

    def to_line(self) -> dict[str, Any]:
        """The session-log fields of the ``reload`` control line."""
        return {
            "config_error": self.error,
            "applied": sorted(self.applied),
            "needs_restart": sorted(self.restart),
        }


def _flat(cfg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for section, body in cfg.to_dict().items():
        for key, value in body.items():
            out[f"{section}.{key}"] = value
    return out


def diff(old: Any, new: Any) -> dict[str, tuple[Any, Any]]:
    """``section.key -> (old, new)`` for every value that differs between two configs."""
    a, b = _flat(old), _flat(new)
    return {k: (a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)}


class Reloader:
    """Re-reads the daemon's config file on SIGHUP and applies the live keys to an App.

    ``load`` is :func:`uwbnav.daemon.config.load_config` (injectable for tests).
    """

    def __init__(self, cfg: Any, load: Callable[[Path], Any] | None = None) -> None:
        if load is None:
            from uwbnav.daemon.config import load_config

            load = load_config
        self.cfg = cfg
        self._load = load

    def check(self) -> tuple[ConfigReload, Any]:
        """Load the file again (blocking: run it off the loop); the result and the new config."""
        try:
            new = self._load(self.cfg.path)
        except (UwbnavError, ValueError, OSError) as e:
            return ConfigReload(error=str(e)), None
        res = ConfigReload()
        for key, change in diff(self.cfg, new).items():
            (res.applied if key in LIVE_KEYS else res.restart)[key] = change
        return res, new

    def apply(self, app: Any, res: ConfigReload, new: Any) -> None:
        """Put the live keys into the running App (on the loop thread) and log what was done."""
        if res.error:
            log.error("SIGHUP: config not reloaded, keeping the running one: %s", res.error)
            return
        if new is None:
            return
        rec = app.recorder
        for key, (old, value) in res.applied.items():
            section, name = key.split(".", 1)
            if key == "log.max_file_mb" and hasattr(rec, "max_file_bytes"):
                rec.max_file_bytes = int(value * 1e6)
            elif key == "log.max_total_mb" and hasattr(rec, "max_total_bytes"):
                rec.max_total_bytes = int(value * 1e6)
            elif key == "map.watch_interval_s" and app.map_watcher is not None:
                app.map_watcher.interval_s = float(value)
            elif name == "stale_after_s":
                for spec in app.specs:
                    if spec.name == section:
                        spec.stale_after_s = float(value)
            log.info("SIGHUP: %s = %r (was %r) applied", key, value, old)
        if res.restart:
            shown = ", ".join(f"{k} ({o!r} -> {n!r})" for k, (o, n) in res.restart.items())
            log.warning("SIGHUP: changed in %s but needs a restart to take effect: %s", self.cfg.path, shown)
        if not res.applied and not res.restart:
            log.info("SIGHUP: config %s unchanged", self.cfg.path)
        # Later reloads compare against what now runs; restart-only keys keep their running value.
        self.cfg = new if not res.restart else self.cfg
