"""AplaySpeaker with its real queue, renderer and subprocess logic; `aplay` replaced by a stand-in.

The stand-in is a shell script that logs "start <file>" and "term <file>" and "plays" for as
long as the file ``play_s`` next to it says, so a test can hold an utterance and cut it. Its TERM
trap is installed before it logs "start", so a cut that follows at once is always logged; it
reads ``play_s`` before it logs "start", so a test that changes it once it sees the start (for
the next utterance) cannot shorten this one (under load the read came after the change, and
the held utterance ended by itself before the cut).
"""

from __future__ import annotations

import asyncio
import os
import stat
import sys
from pathlib import Path

import pytest

from uwbnav.drivers.speech import AplaySpeaker, make_speaker
from uwbnav.drivers.speech.render import cache_name
from uwbnav.records import Priority, Say

PLAYER = """#!/bin/sh
dir=$(dirname "$0")
for last; do :; done
trap 'echo "term $last" >> "$dir/log"; exit 143' TERM
secs=$(cat "$dir/play_s" 2>/dev/null || echo 0)
echo "start $last" >> "$dir/log"
if [ -f "$dir/fail" ]; then echo "aplay: main:831: audio open error: No such device" >&2; exit 1; fi
sleep "$secs" &
wait $!
echo "done $last" >> "$dir/log"
"""


@pytest.fixture
def player(tmp_path: Path) -> Path:
    d = tmp_path / "player"
    d.mkdir()
    exe = d / "fake-aplay"
    exe.write_text(PLAYER)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    (d / "play_s").write_text("0")
    return exe


def log_lines(player: Path) -> list[str]:
    p = player.parent / "log"
    return p.read_text().splitlines() if p.exists() else []


async def wait_for_log(player: Path, needle: str, timeout_s: float = 10.0) -> None:
    async def poll() -> None:
        while not any(needle in line for line in log_lines(player)):
            await asyncio.sleep(0.01)

    await asyncio.wait_for(poll(), timeout_s)


def say(command: str, text: str, priority: Priority = Priority.TURN) -> Say:
    return Say(t=0.0, command=command, text=text, priority=priority)


def wav(cache: Path, voice: str, text: str) -> str:
    return str(cache / cache_name(voice, 170, text))


@pytest.mark.audio
async def test_prerenders_plays_in_order_and_reuses_cache(tmp_path, player):
    cache = tmp_path / "cache"
    sp = make_speaker("aplay", cache_dir=cache, player=(str(player),), pre_tone=False, engines=("espeak-ng",))
    sp.prerender({"go_straight": "Go straight", "turn_left": "Turn left"}, "en")
    sp.prerender({"go_straight": "Đi thẳng"}, "vi")
    await sp.start()
    assert sp.health.state == "ok", sp.health
    assert os.path.isfile(wav(cache, "en", "Turn left")) and os.path.isfile(wav(cache, "vi", "Đi thẳng"))
    sp.tone("ready")
    await sp.wait_idle()
    sp.say(say("go_straight", "Đi thẳng"), "vi")
    sp.say(say("distance", "Five metres to the kitchen", Priority.INFO), "en")  # not prerendered
    await sp.wait_idle()
    await sp.close()
    started = [line.split(" ", 1)[1] for line in log_lines(player) if line.startswith("start")]
    assert started == [
        str(cache / "tones" / "ready.wav"),
        wav(cache, "vi", "Đi thẳng"),
        wav(cache, "en", "Five metres to the kitchen"),
    ]
    assert sp._worker is not None and sp._worker.rendered == 4

    again = AplaySpeaker(cache_dir=cache, player=(str(player),))
    again.prerender({"go_straight": "Go straight"}, "en")
    await again.start()
    await again.close()
    assert again._worker is not None and again._worker.rendered == 0  # found in the cache


@pytest.mark.audio
async def test_safety_kills_the_playing_process(tmp_path, player):
    cache = tmp_path / "cache"
    sp = AplaySpeaker(cache_dir=cache, player=(str(player),), pre_tone=False)
    sp.prerender({"turn_left": "Turn left", "lost": "Stop. Position lost."}, "en")
    await sp.start()
    (player.parent / "play_s").write_text("30")
    sp.say(say("turn_left", "Turn left"), "en")
    await wait_for_log(player, "start " + wav(cache, "en", "Turn left"))
    (player.parent / "play_s").write_text("0")
    sp.say(say("position_lost", "Stop. Position lost.", Priority.SAFETY), "en")
    await wait_for_log(player, "done " + wav(cache, "en", "Stop. Position lost."))
    await sp.wait_idle()  # the player has logged "done"; let the speaker see it exit
    await sp.close()
    lines = log_lines(player)
    assert lines.index("term " + wav(cache, "en", "Turn left")) < lines.index(
        "start " + wav(cache, "en", "Stop. Position lost.")
    )
    assert sp.health.counters["preempted"] == 1 and sp.health.counters["cut"] == 1


@pytest.mark.audio
async def test_stop_terminates_player_and_pre_tone_comes_first(tmp_path, player):
    cache = tmp_path / "cache"
    sp = AplaySpeaker(cache_dir=cache, player=(str(player),))
    await sp.start()
    (player.parent / "play_s").write_text("30")
    sp.say(say("turn_right", "Turn right"), "en")  # rendered on demand
    await wait_for_log(player, "start " + str(cache / "tones" / "notify.wav"))
    await sp.stop()
    await sp.close()
    lines = log_lines(player)
    assert lines[-1] == "term " + str(cache / "tones" / "notify.wav")
    assert not any(wav(cache, "en", "Turn right") in line for line in lines)  # the queue went too


async def test_failing_player_goes_silent_and_recovers(tmp_path, player):
    (player.parent / "fail").write_text("")
    sp = AplaySpeaker(cache_dir=tmp_path / "cache", player=(str(player),), engines=())
    await sp.start()
    for _ in range(3):
        sp.tone("confirm")
        await sp.wait_idle()
    assert sp.health.state == "silent" and "No such device" in sp.health.detail
    (player.parent / "fail").unlink()
    sp.tone("confirm")
    await sp.wait_idle()
    assert sp.health.state == "tones-only"  # audio is back; TTS was never there (engines=())
    await sp.close()


async def test_missing_player_and_no_tts_never_crash(tmp_path):
    sp = AplaySpeaker(cache_dir=tmp_path / "cache", player=("/nonexistent/aplay", "-q"), engines=())
    sp.prerender({"go": "Go straight"}, "en")
    await sp.start()
    assert sp.health.state == "silent" and "not found" in sp.health.detail
    sp.say(say("go_straight", "Go straight"), "en")
    sp.tone("ready")
    await sp.wait_idle()
    await sp.close()
    assert sp.health.state == "closed"


async def test_no_tts_engine_plays_priority_tones(tmp_path, player):
    sp = AplaySpeaker(cache_dir=tmp_path / "cache", player=(str(player),), engines=())
    sp.prerender({"go": "Go straight"}, "en")
    await sp.start()
    assert sp.health.state == "tones-only" and "no TTS engine" in sp.health.detail
    sp.say(say("arrived", "Arrived at goal", Priority.ARRIVAL), "en")
    await sp.wait_idle()
    await sp.close()
    started = [line for line in log_lines(player) if line.startswith("start")]
    assert started == ["start " + str(tmp_path / "cache" / "tones" / "arrived.wav")]


async def test_real_aplay_without_sound_card_degrades_not_crashes(tmp_path):
    if sys.platform != "linux":
        pytest.skip("ALSA only")
    sp = AplaySpeaker(cache_dir=tmp_path / "cache", engines=())
    await sp.start()
    for _ in range(3):
        sp.tone("confirm")
        await sp.wait_idle()
    # on a machine with a sound card this plays three beeps and stays healthy
    assert sp.health.state in ("silent", "tones-only")
    await sp.close()


@pytest.mark.audio
async def test_misspelt_voice_goes_tones_only_and_says_why(tmp_path, player, caplog):
    cache = tmp_path / "cache"
    sp = AplaySpeaker(cache_dir=cache, voices={"vi": "vietnamse"}, player=(str(player),), pre_tone=False)
    sp.prerender({"go_straight": "Đi thẳng", "turn_left": "Rẽ trái"}, "vi")
    await sp.start()
    assert sp.health.state == "tones-only"
    assert "vietnamse" in sp.health.detail and "does not exist" in sp.health.detail
    assert any("tones-only" in r.getMessage() for r in caplog.records)
    sp.say(say("turn_left", "Rẽ trái"), "vi")
    await sp.wait_idle()
    await sp.close()
    started = [line for line in log_lines(player) if line.startswith("start")]
    assert started == ["start " + str(cache / "tones" / "notify.wav")]


@pytest.mark.audio
async def test_phrase_that_cannot_be_rendered_still_makes_a_sound(tmp_path, player):
    cache = tmp_path / "cache"
    sp = AplaySpeaker(
        cache_dir=cache, voices={"en": "en", "xx": "zz-none"}, player=(str(player),), pre_tone=False
    )
    sp.prerender({"go_straight": "Go straight"}, "en")
    await sp.start()
    assert sp.health.state == "ok"
    sp.say(say("position_lost", "Stop", Priority.SAFETY), "xx")  # not in the cache, cannot be rendered
    sp.say(say("go_straight", "Go straight", Priority.INFO), "en")
    await sp.wait_idle()
    await sp.close()
    started = [line.split(" ", 1)[1] for line in log_lines(player) if line.startswith("start")]
    assert started == [str(cache / "tones" / "alert.wav"), wav(cache, "en", "Go straight")]
    assert sp.health.counters["render_errors"] == 1 and sp.health.counters["spoken_as_tone"] == 1
