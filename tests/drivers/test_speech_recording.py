"""The shared Speaker machinery, observed through the RecordingSpeaker (manual mode: no timing)."""

from __future__ import annotations

import pytest

from uwbnav.drivers.speech import ConsoleSpeaker, RecordingSpeaker, make_speaker
from uwbnav.errors import ConfigError
from uwbnav.records import Priority, Say


def say(command: str, priority: Priority = Priority.TURN) -> Say:
    return Say(t=0.0, command=command, text=command.replace("_", " "), priority=priority)


async def test_a_turn_cuts_a_playing_notice_which_is_said_again_after_it():
    sp = RecordingSpeaker(manual=True)
    await sp.start()
    sp.say(say("dest_kitchen", Priority.INFO), "en")
    await sp.wait_playing("say:dest_kitchen")
    sp.say(say("turn_left"), "en")  # cuts the notice, which goes back in the queue
    sp.say(say("rotate_left"), "en")  # a newer turn replaces the queued one
    sp.say(say("go_straight"), "en")
    await sp.wait_playing("say:go_straight")
    sp.release()
    await sp.wait_playing("say:dest_kitchen")
    sp.release()
    await sp.wait_idle()
    assert sp.commands == ["dest_kitchen", "go_straight", "dest_kitchen"]
    assert sp.health.counters["replaced"] == 2
    assert sp.health.counters["cut"] == 1
    await sp.close()


async def test_safety_cuts_the_current_utterance_and_stale_turns():
    sp = RecordingSpeaker(manual=True)
    await sp.start()
    sp.say(say("turn_right"), "vi")
    await sp.wait_playing("say:turn_right")
    sp.say(say("turn_left"), "vi")  # queued behind the playing one
    sp.say(say("position_lost", Priority.SAFETY), "vi")
    await sp.wait_playing("say:position_lost")
    sp.release()
    await sp.wait_idle()
    assert sp.commands == ["turn_right", "position_lost"]
    assert [s.command for s, _ in sp.interrupted] == ["turn_right"]
    assert ("cut", "say:turn_right") in sp.events
    assert all(lang == "vi" for _, lang in sp.spoken)
    await sp.close()


async def test_arrival_waits_for_the_current_turn_then_goes_first():
    sp = RecordingSpeaker(manual=True)
    await sp.start()
    sp.say(say("turn_left"), "en")
    await sp.wait_playing()
    sp.say(say("distance_3", Priority.INFO), "en")
    sp.say(say("arrived", Priority.ARRIVAL), "en")
    sp.release()
    await sp.wait_playing("say:arrived")
    sp.release()
    await sp.wait_playing("say:distance_3")
    sp.release()
    await sp.wait_idle()
    assert sp.commands == ["turn_left", "arrived", "distance_3"]
    assert sp.interrupted == []
    await sp.close()


async def test_stop_cuts_and_drops_everything():
    sp = RecordingSpeaker(manual=True)
    await sp.start()
    sp.say(say("turn_left"), "en")
    await sp.wait_playing()
    sp.say(say("info", Priority.INFO), "en")
    await sp.stop()
    assert sp.playing is None and sp.pending == []
    assert sp.commands == ["turn_left"] and len(sp.interrupted) == 1
    await sp.close()
    assert sp.health.state == "closed"


async def test_pre_tone_precedes_speech_and_tones_only_replaces_it():
    sp = RecordingSpeaker(pre_tone=True)
    await sp.start()
    sp.say(say("position_lost", Priority.SAFETY), "en")
    sp.say(say("go_straight"), "en")
    await sp.wait_idle()
    assert sp.events == [
        ("tone", "alert"),
        ("say", "position_lost", "en"),
        ("tone", "notify"),
        ("say", "go_straight", "en"),
    ]
    await sp.close()

    degraded = RecordingSpeaker(tones_only=True)
    await degraded.start()
    assert degraded.health.state == "tones-only"
    degraded.say(say("arrived", Priority.ARRIVAL), "en")
    degraded.tone("ready")
    await degraded.wait_idle()
    assert degraded.spoken == [] and degraded.tones == ["arrived", "ready"]
    await degraded.close()


async def test_say_before_start_is_played_after_start_and_prerender_is_recorded():
    sp = RecordingSpeaker()
    sp.prerender({"go_straight": "Go straight", "empty": ""}, "en")
    sp.say(say("go_straight"), "en")
    await sp.start()
    await sp.wait_idle()
    assert sp.commands == ["go_straight"]
    assert sp.prerendered == [("go_straight", "Go straight", "en")]
    with pytest.raises(ValueError, match="unknown tone"):
        sp.tone("fanfare")
    await sp.close()


async def test_console_speaker_prints_lines(tmp_path):
    lines: list[str] = []
    sp = make_speaker("console", cache_dir=tmp_path, print_fn=lines.append)
    assert isinstance(sp, ConsoleSpeaker)
    await sp.start()
    sp.tone("ready")
    sp.say(say("turn_left"), "en")
    await sp.wait_idle()
    await sp.close()
    # both were queued in one loop iteration: the turn (TURN) outranks the ready beep (INFO)
    assert lines == ["say [en] turn_left: turn left", "tone ready"]


def test_make_speaker_rejects_unknown_kind(tmp_path):
    assert isinstance(make_speaker("recording", cache_dir=tmp_path), RecordingSpeaker)
    with pytest.raises(ConfigError, match="festival"):
        make_speaker("festival", cache_dir=tmp_path)
