"""The button state machine in every state, with both short presses and holds."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from uwbnav.guidance import (
    CancelNavigation,
    Catalog,
    RepeatLast,
    Selector,
    StartNavigation,
)
from uwbnav.guidance.actions import WhereAmI
from uwbnav.records import ButtonEvent, Say

CAT = Catalog.load()


@dataclass
class Dest:  # duck-typed like uwbnav.planning.Destination
    name: str
    x_m: float
    y_m: float
    spoken: dict = field(default_factory=dict)


DESTS = [
    Dest("kitchen", 1.0, 1.0, {"en": "Kitchen", "vi": "Nhà bếp"}),
    Dest("door", 6.0, 6.0, {"en": "Front door", "vi": "Cửa chính"}),
    Dest("desk", 3.0, 5.0, {}),  # no spoken names: falls back to the map name
]


def press(sel, button, t=0.0, navigating=False, action="press"):
    return sel.on_button(ButtonEvent(t=t, button=button, action=action), navigating=navigating)


def texts(actions):
    return [a.text for a in actions if isinstance(a, Say)]


def test_select_cycles_and_speaks_each_name_then_wraps():
    sel = Selector(DESTS, CAT, "en")
    assert sel.selected is None and sel.state == "idle"
    assert texts(press(sel, "select")) == ["Kitchen."]
    assert texts(press(sel, "select")) == ["Front door."]
    assert texts(press(sel, "select")) == ["desk."]
    assert texts(press(sel, "select")) == ["Kitchen."]
    assert sel.selected.name == "kitchen" and sel.state == "selecting"


def test_vietnamese_names():
    sel = Selector(DESTS, CAT, "vi")
    assert texts(press(sel, "select")) == ["Nhà bếp."]
    assert texts(press(sel, "start")) == []


def test_start_navigates_to_the_announced_destination():
    sel = Selector(DESTS, CAT)
    press(sel, "select")
    press(sel, "select")
    (a,) = press(sel, "start", t=3.0)
    assert a == StartNavigation(t=3.0, destination_name="door")


def test_start_with_nothing_selected():
    sel = Selector(DESTS, CAT)
    (a,) = press(sel, "start")
    assert isinstance(a, Say) and a.command == "no_destination"


def test_select_while_navigating_does_not_change_the_destination():
    sel = Selector(DESTS, CAT)
    press(sel, "select")
    (a,) = press(sel, "select", navigating=True)
    assert a.command == "still_navigating" and a.text == "Going to Kitchen. Press cancel to stop."
    assert sel.selected.name == "kitchen"


def test_start_while_navigating_repeats_the_instruction():
    sel = Selector(DESTS, CAT)
    press(sel, "select")
    assert press(sel, "start", t=2.0, navigating=True) == [RepeatLast(t=2.0)]


def test_cancel_twice_then_thrice():
    sel = Selector(DESTS, CAT)
    press(sel, "select")
    first = press(sel, "cancel", t=5.0, navigating=True)
    assert first[0] == CancelNavigation(t=5.0)
    assert [a.command for a in first[1:]] == ["cancelled"]
    assert sel.selected.name == "kitchen"  # back to selection: start resumes the same trip
    assert press(sel, "start", t=6.0) == [StartNavigation(t=6.0, destination_name="kitchen")]
    second = press(sel, "cancel", t=7.0)  # not navigating any more
    assert [a.command for a in second] == ["selection_cleared"]
    assert sel.selected is None
    third = press(sel, "cancel", t=8.0)
    assert [a.command for a in third] == ["nothing_to_cancel"]
    assert not any(isinstance(a, CancelNavigation) for a in second + third)


@pytest.mark.parametrize("navigating", [False, True])
def test_holds_in_every_state(navigating):
    sel = Selector(DESTS, CAT)
    for selected in (False, True):
        if selected:
            press(sel, "select")
        assert press(sel, "select", t=1.0, navigating=navigating, action="hold") == [RepeatLast(t=1.0)]
        assert press(sel, "start", t=1.0, navigating=navigating, action="hold") == [WhereAmI(t=1.0)]
        (h,) = press(sel, "cancel", t=1.0, navigating=navigating, action="hold")
        assert h.command == "help"
    assert sel.selected.name == "kitchen"  # holds never change the selection


def test_no_destinations_and_unknown_events():
    sel = Selector([], CAT)
    assert [a.command for a in press(sel, "select")] == ["no_destinations"]
    assert [a.command for a in press(sel, "start")] == ["no_destination"]
    assert press(sel, "joystick") == []
    assert press(sel, "select", action="double") == []


def test_map_reload_keeps_selection_by_name():
    sel = Selector(DESTS, CAT)
    press(sel, "select")
    press(sel, "select")  # door
    sel.set_destinations([DESTS[1], DESTS[2]])
    assert sel.selected.name == "door"
    sel.set_destinations([DESTS[0]])
    assert sel.selected is None
    assert sel.select_by_name("kitchen").name == "kitchen"
    with pytest.raises(KeyError):
        sel.select_by_name("attic")


def test_phrases_and_last_said():
    sel = Selector(DESTS, CAT, "vi")
    texts_ = [t for _, t in sel.phrases()]
    assert "Cửa chính." in texts_ and "Đang đi đến Nhà bếp. Nhấn hủy để dừng." in texts_
    press(sel, "select")
    assert sel.last_said.text == "Nhà bếp."
