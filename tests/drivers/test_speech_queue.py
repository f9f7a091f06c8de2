"""The pure queue rules: priority order, turn replacement, safety pre-emption, bound."""

from __future__ import annotations

from uwbnav.drivers.speech.queue import UtteranceQueue
from uwbnav.records import Priority, Say


def say(command: str, priority: Priority, t: float = 0.0) -> Say:
    return Say(t=t, command=command, text=command.replace("_", " "), priority=priority)


def drain(q: UtteranceQueue) -> list[str]:
    out = []
    while (u := q.pop()) is not None:
        out.append(u.label)
    return out


def test_priority_order_then_fifo():
    q = UtteranceQueue()
    q.push_say(say("dest_kitchen", Priority.INFO), "en")
    q.push_say(say("turn_left", Priority.TURN), "en")
    q.push_say(say("distance_5", Priority.INFO), "en")
    q.push_say(say("arrived", Priority.ARRIVAL), "en")
    q.push_say(say("position_lost", Priority.SAFETY), "en")
    # the safety prompt drops the queued (stale) turn instruction
    assert drain(q) == ["say:position_lost", "say:arrived", "say:dest_kitchen", "say:distance_5"]


def test_newer_turn_replaces_queued_turn():
    q = UtteranceQueue()
    q.push_say(say("turn_left", Priority.TURN), "en")
    res = q.push_say(say("rotate_left", Priority.TURN), "en")
    assert [u.label for u in res.replaced] == ["say:turn_left"]
    res = q.push_say(say("go_straight", Priority.TURN), "en")
    assert drain(q) == ["say:go_straight"]


def test_same_command_is_not_queued_twice():
    q = UtteranceQueue()
    q.push_say(say("position_lost", Priority.SAFETY, t=1.0), "en")
    q.push_say(say("position_lost", Priority.SAFETY, t=2.0), "en")
    items = q.items()
    assert len(items) == 1 and items[0].say is not None and items[0].say.t == 2.0
    q.push_tone("confirm")
    q.push_tone("confirm")
    assert [u.label for u in q.items()] == ["say:position_lost", "tone:confirm"]


def test_only_safety_preempts_and_not_another_safety():
    q = UtteranceQueue()
    q.push_say(say("turn_left", Priority.TURN), "en")
    current = q.pop()
    assert not q.push_say(say("arrived", Priority.ARRIVAL), "en", current).preempt
    assert not q.push_say(say("turn_right", Priority.TURN), "en", current).preempt
    assert q.push_say(say("position_lost", Priority.SAFETY), "en", current).preempt
    assert not q.push_say(say("position_lost", Priority.SAFETY), "en", None).preempt
    q.clear()
    q.push_say(say("obstacle", Priority.SAFETY), "en")
    cur = q.pop()
    assert not q.push_say(say("position_lost", Priority.SAFETY), "en", cur).preempt
    q.clear()
    q.push_say(say("dest_kitchen", Priority.INFO), "en")
    assert q.push_tone("alert", q.pop()).preempt  # the alert earcon is a safety sound


def test_bounded_queue_drops_least_urgent_oldest():
    q = UtteranceQueue(max_len=3)
    q.push_say(say("info_a", Priority.INFO), "en")
    q.push_say(say("info_b", Priority.INFO), "en")
    q.push_say(say("arrived", Priority.ARRIVAL), "en")
    res = q.push_say(say("position_lost", Priority.SAFETY), "en")
    assert [u.label for u in res.dropped] == ["say:info_a"]
    assert drain(q) == ["say:position_lost", "say:arrived", "say:info_b"]


def test_tone_priorities():
    q = UtteranceQueue()
    q.push_tone("ready")
    q.push_tone("confirm")
    q.push_tone("arrived")
    q.push_tone("alert")
    assert drain(q) == ["tone:alert", "tone:arrived", "tone:confirm", "tone:ready"]


def test_arrival_drops_queued_turns_but_keeps_information():
    q = UtteranceQueue()
    q.push_say(say("turn_left", Priority.TURN), "en")
    q.push_say(say("distance_goal", Priority.INFO), "en")
    res = q.push_say(say("arrived", Priority.ARRIVAL), "en")
    assert [u.label for u in res.replaced] == ["say:turn_left"]
    assert drain(q) == ["say:arrived", "say:distance_goal"]


def test_arrival_cuts_a_notice_that_is_playing_and_does_not_repeat_it():
    q = UtteranceQueue()
    q.push_say(say("navigating_to", Priority.INFO), "en")
    playing = q.pop()
    res = q.push_say(say("arrived", Priority.ARRIVAL), "en", playing)
    assert res.preempt
    assert drain(q) == ["say:arrived"]  # "Going to the kitchen" after "arrived" is no news
    # a direction prompt playing is not cut: arrival waits for it (its timing counts that)
    q.push_say(say("slight_left", Priority.TURN), "en")
    assert not q.push_say(say("arrived", Priority.ARRIVAL), "en", q.pop()).preempt
