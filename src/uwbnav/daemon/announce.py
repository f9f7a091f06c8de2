"""What the daemon itself says (as opposed to guidance): ready, and a device that stopped or came back.

These are pure functions of a control line of the session log and the Navigator's state, used by
the live daemon *and* by ``uwbnav replay``, so a replayed session says exactly what the helmet
said. While a trip is running the guide already says "Stop. Position lost." when fixes go stale,
so a device fault is then left to guidance instead of being said twice.
"""

from __future__ import annotations

from typing import Any

from uwbnav.records import Priority, Say

#: Source name → (catalog key when it goes silent, key when it is back). Buttons are event
#: sources: silence is normal and a failure cannot be told from an idle user, so no voice.
DEVICE_KEYS: dict[str, tuple[str, str]] = {
    "uwb": ("position_lost", "position_back"),
    "imu": ("heading_lost", "heading_back"),
}

#: Navigator states in which guidance itself announces lost/back.
GUIDED_STATES = ("navigating",)


def _say(catalog: Any, lang: str, t: float, key: str, priority: Priority) -> Say:
    try:
        text = catalog.text(key, lang)
    except (KeyError, ValueError):
        text = key.replace("_", " ")
    return Say(t, key, text, priority)


def ready_says(t: float, catalog: Any, lang: str) -> list[Say]:
    """The spoken "ready" after start-up (after the ready tone)."""
    return [_say(catalog, lang, t, "ready", Priority.INFO)]


def source_says(line: dict[str, Any], nav_state: str, catalog: Any, lang: str) -> list[Say]:
    """What to say for a ``{"type": "source", "source", "state"}`` control line."""
    keys = DEVICE_KEYS.get(str(line.get("source")))
    if keys is None or nav_state in GUIDED_STATES:
        return []
    t = float(line["t"])
    if line.get("state") == "lost":
        return [_say(catalog, lang, t, keys[0], Priority.SAFETY)]
    if line.get("state") == "ok" and line.get("was") == "lost":
        return [_say(catalog, lang, t, keys[1], Priority.INFO)]
    return []
