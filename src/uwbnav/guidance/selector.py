"""The three-button destination selector (the paper's head-mounted buttons).

Short presses:

=========  ==========================================  =========================================
button     not navigating                              navigating
=========  ==========================================  =========================================
select     next destination (wraps), speaks its name   "Going to X. Press cancel to stop."
start      StartNavigation to the announced one;       RepeatLast (say the current instruction)
           "No destination selected" if none
cancel     clears the selection; "Nothing to cancel"   CancelNavigation + "Navigation stopped";
           when there is none                          the destination stays selected
=========  ==========================================  =========================================

Long presses (``action == "hold"``, in any state): select → RepeatLast, start → WhereAmI,
cancel → spoken help. The button driver must report one push as *either* a press (on release)
or a hold (when the hold time elapses), never both.

Whether a trip is running is the Navigator's knowledge, passed in as ``navigating``; the
selector owns only which destination is announced.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

from uwbnav.guidance.actions import CancelNavigation, RepeatLast, StartNavigation, WhereAmI
from uwbnav.guidance.catalog import Catalog
from uwbnav.records import ButtonEvent, Priority, Say

SELECTOR_KEYS: tuple[str, ...] = (
    "destination",
    "no_destination",
    "no_destinations",
    "still_navigating",
    "cancelled",
    "selection_cleared",
    "nothing_to_cancel",
    "help",
)

Action = Say | StartNavigation | CancelNavigation | RepeatLast | WhereAmI


class DestinationLike(Protocol):
    """What the selector needs of ``uwbnav.planning.Destination`` (duck-typed on purpose)."""

    name: str
    x_m: float
    y_m: float
    spoken: Mapping[str, str]


def spoken_name(dest: Any, lang: str) -> str:
    """The destination's name to speak in ``lang``: its spoken name, else English, else its id."""
    spoken = getattr(dest, "spoken", None) or {}
    return str(spoken.get(lang) or spoken.get("en") or dest.name)


class Selector:
    """Destination selection by buttons; returns what to say and what to start or cancel."""

    def __init__(self, destinations: Sequence[Any], catalog: Catalog, lang: str = "en") -> None:
        catalog.require(SELECTOR_KEYS, lang)
        self._cat = catalog
        self._lang = lang
        self._dests: tuple[Any, ...] = tuple(destinations)
        self._index: int | None = None
        self.last_said: Say | None = None

    @property
    def destinations(self) -> tuple[Any, ...]:
        return self._dests

    @property
    def selected(self) -> Any | None:
        """The announced destination, or ``None``."""
        return None if self._index is None else self._dests[self._index]

    @property
    def state(self) -> str:
        """``idle`` (nothing announced) or ``selecting``."""
        return "idle" if self._index is None else "selecting"

    def set_destinations(self, destinations: Sequence[Any]) -> None:
        """Replace the list (map reload), keeping the selection when its name still exists."""
        name = None if self.selected is None else self.selected.name
        self._dests = tuple(destinations)
        names = [d.name for d in self._dests]
        self._index = names.index(name) if name in names else None

    def select_by_name(self, name: str) -> Any:
        """Select a destination by its map name (``Navigator.navigate_to``); ``KeyError`` if absent."""
        for i, d in enumerate(self._dests):
            if d.name == name:
                self._index = i
                return d
        raise KeyError(name)

    def on_button(self, ev: ButtonEvent, *, navigating: bool) -> list[Action]:
        """One debounced button event; unknown buttons or actions are ignored."""
        t = ev.t
        if ev.action == "hold":
            if ev.button == "select":
                return [RepeatLast(t=t)]
            if ev.button == "start":
                return [WhereAmI(t=t)]
            if ev.button == "cancel":
                return [self._say(t, "help")]
            return []
        if ev.action != "press":
            return []
        if ev.button == "select":
            if navigating:
                return [self._say(t, "still_navigating", destination=self._current_name())]
            if not self._dests:
                return [self._say(t, "no_destinations")]
            self._index = 0 if self._index is None else (self._index + 1) % len(self._dests)
            return [
                self._say(t, "destination", destination=spoken_name(self._dests[self._index], self._lang))
            ]
        if ev.button == "start":
            if navigating:
                return [RepeatLast(t=t)]
            if self.selected is None:
                return [self._say(t, "no_destination")]
            return [StartNavigation(t=t, destination_name=self.selected.name)]
        if ev.button == "cancel":
            if navigating:
                return [CancelNavigation(t=t), self._say(t, "cancelled")]
            if self._index is not None:
                self._index = None
                return [self._say(t, "selection_cleared")]
            return [self._say(t, "nothing_to_cancel")]
        return []

    def phrases(self) -> list[tuple[str, str]]:
        """Every ``(command, text)`` the selector can say, for pre-rendering."""
        names = [spoken_name(d, self._lang) for d in self._dests]
        return [
            (k, txt) for k, txt in self._cat.renderings(self._lang, destination=names) if k in SELECTOR_KEYS
        ]

    def _current_name(self) -> str:
        sel = self.selected
        return spoken_name(sel, self._lang) if sel is not None else ""

    def _say(self, t: float, key: str, **fields: Any) -> Say:
        s = Say(t=t, command=key, text=self._cat.text(key, self._lang, **fields), priority=Priority.INFO)
        self.last_said = s
        return s
