"""The live ``sim`` backends: one shared world, records paced on the clock, buttons like a person."""

from __future__ import annotations

import asyncio

import pytest

from uwbnav.planning import load_map
from uwbnav.records import ButtonEvent, Heading, Range, Say
from uwbnav.sim.sources import SimSession, SimSource
from uwbnav.sim.trial import bundled_map


@pytest.fixture
def session() -> SimSession:
    return SimSession(load_map(bundled_map("lab")), seed=4, speed=50.0, pause_s=0.0)


async def _take(src: SimSource, n: int) -> list:
    out = []
    async for rec in src:
        out.append(rec)
        if len(out) >= n:
            break
    return out


async def test_sources_share_one_world_and_pace_time(session: SimSession) -> None:
    uwb, imu = SimSource(session, "uwb"), SimSource(session, "imu")
    ranges, heads = await asyncio.wait_for(asyncio.gather(_take(uwb, 8), _take(imu, 8)), 10)
    assert all(isinstance(r, Range) for r in ranges) and all(isinstance(h, Heading) for h in heads)
    assert [r.t for r in ranges] == sorted(r.t for r in ranges)
    await uwb.close()
    await imu.close()
    await session.stop()


async def test_person_selects_the_wanted_destination_then_starts(session: SimSession) -> None:
    buttons = SimSource(session, "buttons")
    first = await asyncio.wait_for(_take(buttons, 1), 10)
    assert first[0] == ButtonEvent(first[0].t, "select", "press")
    target = session._trip.destination
    other = next(d for d in session.navmap.destinations if d is not target)
    # each name is heard when it has been said (the speaker's own timing), then pressed on
    session.hear(Say(session.clock.now, "destination", f"{other.spoken.get('en', other.name)}."))
    nxt = await asyncio.wait_for(_take(buttons, 1), 10)
    session.hear(Say(session.clock.now, "destination", f"{target.spoken.get('en', target.name)}."))
    nxt += await asyncio.wait_for(_take(buttons, 1), 10)
    assert [b.button for b in nxt] == ["select", "start"]
    session.hear(Say(session.clock.now, "go_straight", "Go straight."))
    await asyncio.sleep(0.1)
    await buttons.close()
    await session.stop()
    assert session.world.walker.queue or session.world.walker.acted


def test_tap_speaker_lets_the_walker_hear(session: SimSession) -> None:
    said = []

    class Speaker:
        def say(self, s):
            said.append(s)

    tap = session.tap_speaker(Speaker())
    t0 = session.clock.now
    tap.say(Say(t0, "go_straight", "Go straight."))
    assert said  # the speaker voices it at once
    assert not session.world.heard  # the person has not heard it yet: it takes its airtime
    session.world.advance(t0 + 3.0)
    assert session.world.heard[-1].command == "go_straight"
    assert session.world.heard[-1].t > t0 + 0.5  # heard when the phrase ended
