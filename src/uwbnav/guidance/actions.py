"""What guidance and selection ask the Navigator to do, besides speaking.

Frozen, slotted value objects like the records in :mod:`uwbnav.records`; they are requests to the
daemon's core, not session-log records, but ``to_dict`` gives a loggable form all the same.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class ReplanRequest:
    """Guidance asks the planner for a new route from where the user actually is."""

    t: float
    x_m: float
    y_m: float
    reason: str  # "off_route"

    def to_dict(self) -> dict[str, Any]:
        return {"type": "replan_request", **asdict(self)}


@dataclass(frozen=True, slots=True)
class StartNavigation:
    """The start button confirmed the announced destination (by its map ``name``)."""

    t: float
    destination_name: str

    def to_dict(self) -> dict[str, Any]:
        return {"type": "start_navigation", **asdict(self)}


@dataclass(frozen=True, slots=True)
class CancelNavigation:
    """The cancel button stopped the trip; selection continues."""

    t: float

    def to_dict(self) -> dict[str, Any]:
        return {"type": "cancel_navigation", **asdict(self)}


@dataclass(frozen=True, slots=True)
class RepeatLast:
    """Select held: say the current (or last) instruction again (``Guide.repeat_last``)."""

    t: float

    def to_dict(self) -> dict[str, Any]:
        return {"type": "repeat_last", **asdict(self)}


@dataclass(frozen=True, slots=True)
class WhereAmI:
    """Start held: say how far the destination is and where (``Guide.where_am_i``)."""

    t: float

    def to_dict(self) -> dict[str, Any]:
        return {"type": "where_am_i", **asdict(self)}
