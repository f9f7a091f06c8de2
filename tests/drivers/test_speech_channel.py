"""The speaker on a clock of its own: queue rules, airtime, what the listener hears and when."""

from __future__ import annotations

import pytest

from uwbnav.drivers.speech.channel import HEARD_SHARE, SpeechChannel
from uwbnav.drivers.speech.durations import PLAYER_LATENCY_S, tone_duration_s
from uwbnav.records import Priority, Say


def one_second(_text: str) -> float:
    return 1.0


def channel(**kw) -> SpeechChannel:
    return SpeechChannel(one_second, "en", pre_tone=False, **kw)


def heard(played) -> list[Say]:
    return [p.heard_say for p in played if p.heard_say is not None]


def test_a_phrase_is_heard_when_it_ends_not_when_it_is_decided() -> None:
    ch = channel()
    assert ch.push(Say(0.0, "turn_left", "Turn left.", Priority.TURN)) == []
    assert heard(ch.advance(0.9)) == []
    got = heard(ch.advance(1.2))
    assert [s.command for s in got] == ["turn_left"]
    assert got[0].t == pytest.approx(PLAYER_LATENCY_S + 1.0)


def test_one_phrase_at_a_time_in_priority_order() -> None:
    ch = channel()
    ch.push(Say(0.0, "navigating_to", "Going to the door.", Priority.INFO))
    ch.push(Say(0.0, "turn_left", "Turn left.", Priority.TURN))  # same instant: the turn first
    got = heard(ch.advance(5.0))
    assert [s.command for s in got] == ["turn_left", "navigating_to"]
    assert got[1].t == pytest.approx(2 * (PLAYER_LATENCY_S + 1.0))


def test_a_safety_phrase_cuts_a_turn_and_the_turn_is_not_heard() -> None:
    ch = channel()
    ch.push(Say(0.0, "turn_left", "Turn left.", Priority.TURN))
    ch.advance(0.3)
    cut = ch.push(Say(0.4, "stop", "Stop.", Priority.SAFETY))
    assert cut and cut[0].cut and not cut[0].heard  # 0.35 s of a 1 s phrase: not understood
    got = heard(ch.advance(3.0))
    assert [s.command for s in got] == ["stop"]
    assert ch.counts["cut"] == 1


def test_a_phrase_cut_when_almost_said_is_still_understood() -> None:
    ch = channel()
    ch.push(Say(0.0, "turn_left", "Turn left.", Priority.TURN))
    t_cut = PLAYER_LATENCY_S + HEARD_SHARE + 0.05
    cut = ch.push(Say(t_cut, "stop", "Stop.", Priority.SAFETY))
    assert cut and cut[0].cut and cut[0].heard


def test_a_newer_turn_replaces_a_queued_one_and_arrival_drops_queued_turns() -> None:
    ch = channel()
    ch.push(Say(0.0, "navigating_to", "Going.", Priority.INFO))
    ch.advance(0.1)
    ch.push(Say(0.2, "turn_left", "Turn left.", Priority.TURN))  # cuts the notice, goes first
    ch.push(Say(0.3, "turn_right", "Turn right.", Priority.TURN))  # replaces the queued turn
    ch.push(Say(0.4, "arrived", "Arrived.", Priority.ARRIVAL))  # drops queued turns
    got = [s.command for s in heard(ch.advance(10.0))]
    # the first turn was already playing; the queued newer one went with the arrival; the cut
    # notice is said again last
    assert got == ["turn_left", "arrived", "navigating_to"]
    assert ch.counts["replaced"] >= 1


def test_pre_tone_and_chime_timing() -> None:
    ch = SpeechChannel(one_second, "en", pre_tone=True)
    s = Say(0.0, "turn_left", "Turn left.", Priority.TURN)
    assert ch.length_s(s) == pytest.approx(2 * PLAYER_LATENCY_S + tone_duration_s("notify") + 1.0)
    chime = Say(0.0, "stop_turning", "Facing the way (chime).", Priority.TURN, tone="confirm")
    assert ch.length_s(chime) == pytest.approx(PLAYER_LATENCY_S + tone_duration_s("confirm"))
    assert ch.heard_at(chime) == pytest.approx(ch.length_s(chime))


def test_heard_at_accounts_for_what_plays_first() -> None:
    ch = channel()
    ch.push(Say(0.0, "where_am_i", "A long answer.", Priority.ARRIVAL))
    ch.advance(0.2)
    later = Say(0.2, "navigating_to", "Going.", Priority.INFO)
    assert ch.heard_at(later) == pytest.approx(2 * (PLAYER_LATENCY_S + 1.0))
    # a direction cue cuts a notice but waits for anything more urgent
    turn = Say(0.2, "turn_left", "Turn left.", Priority.TURN)
    assert ch.heard_at(turn) == pytest.approx(2 * (PLAYER_LATENCY_S + 1.0))


def test_heard_at_knows_the_arrival_cuts_a_notice_as_the_queue_does() -> None:
    # the guide times "arrived" by this prediction: it must match what the speaker then does
    ch = channel()
    ch.push(Say(0.0, "navigating_to", "Going to the kitchen, five metres.", Priority.INFO))
    ch.advance(0.2)
    arrived = Say(0.2, "arrived", "Arrived.", Priority.ARRIVAL)
    predicted = ch.heard_at(arrived)
    assert predicted == pytest.approx(0.2 + PLAYER_LATENCY_S + 1.0)  # not after the notice
    ch.push(arrived)
    got = [p for p in ch.advance(10.0) if p.heard]
    assert [p.say.command for p in got if p.say is not None] == ["arrived"]
    assert got[0].t_end == pytest.approx(predicted)
