"""Saying an instruction, and what the guide then expects of the person.

Each prompt is timed from when it will have been *heard* (the speaker's timing), and sets what
follows: the state the trip moves to, what is watched, and how long no other direction prompt
is said (:attr:`Steering.quiet_until`) so that one instruction can be carried out in one go.
"""

from __future__ import annotations

from uwbnav.frames import wrap360
from uwbnav.guidance.deviation import GO_STRAIGHT, TURN_LEFT, TURN_RIGHT, direction_of
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.turn_watch import TurnWatch
from uwbnav.guidance.voice import STOP_TONE, clock_of


def turn_prompt(
    c: GuideContext, t: float, out: list[Out], cmd: str, target: float, dev: float, *, walking: bool
) -> None:
    """A turn (on the spot, or walking at a corner) toward ``target``; the chime will end it."""
    m = c.motion
    assert m.heading is not None
    if cmd in (TURN_LEFT, TURN_RIGHT):
        # a turn is said with where it ends, so a person can judge it in one go
        s = c.voice.say(t, f"{cmd}_clock", out, command=cmd, clock=clock_of(dev))
    else:
        # a nudge needs no number; a rotation is ended by the chime, and its prompt is kept
        # short: someone turning on the spot who hears nothing soon walks on by themselves
        s = c.voice.say(t, cmd, out)
    heard = c.voice.heard_at(s)
    c.steer.dir_heard_t = heard
    sign = direction_of(cmd)
    c.steer.watch = TurnWatch(cmd, sign, wrap360(target), m.heading, t, heard, walking)
    c.reaction.prompted(heard, sign, m.heading, turning=m.turning())
    c.state = TripState.TURN
    c.steer.go_heard_t = None
    # the same prompt again only once it could have been acted on (the watch decides sooner
    # for a turn not begun)
    c.steer.quiet_until = heard + c.p.turn_start_s


def send_off(c: GuideContext, t: float, out: list[Out], *, spoken: bool) -> None:
    """'Go straight': spoken to a user standing at the start, the chime after a turn."""
    st = c.steer
    s = c.voice.say(t, GO_STRAIGHT, out) if spoken else c.voice.chime(t, out, walking=True)
    heard = c.voice.heard_at(s)
    if not spoken and st.watch is not None and st.watch.delay_s is not None:
        # a walking turn teaches the simple delay, not the turning rate on the spot
        st.chime_heard = (heard, st.watch.sign, st.watch.delay_s)
        st.chime_turn = None
    st.watch = None
    c.state = TripState.WALK
    st.go_heard_t = heard
    st.quiet_until = heard + c.reaction.delay_s + c.p.effect_s


def nudge(c: GuideContext, t: float, out: list[Out], cmd: str) -> None:
    """A "slight" to a standing user: they turn a little and set off; the walk is then guided."""
    heard = _slight(c, t, out, cmd, turning=False)
    c.state = TripState.WALK
    c.steer.go_heard_t = heard


def correction(c: GuideContext, t: float, out: list[Out], cmd: str) -> None:
    """A "slight" to a walking user: one correction, then quiet until it has taken effect."""
    _slight(c, t, out, cmd, turning=c.motion.turning())


def _slight(c: GuideContext, t: float, out: list[Out], cmd: str, *, turning: bool) -> float:
    """Say a "slight"; no other direction until it was heard and acted on. Returns when heard."""
    s = c.voice.say(t, cmd, out)
    heard = c.voice.heard_at(s)
    c.steer.dir_heard_t = heard
    c.reaction.prompted(heard, direction_of(cmd), c.motion.heading, turning=turning)
    c.steer.quiet_until = heard + c.reaction.delay_s + c.p.effect_s
    return heard


def halt(c: GuideContext, t: float, out: list[Out]) -> None:
    """ "Stop." (the alert earcon) for danger ahead: the trip starts over once they stand."""
    s = c.voice.say(t, "stop", out, tone=STOP_TONE)
    c.reset_steering()
    c.state = TripState.HALT
    c.steer.halt_heard_t = c.voice.heard_at(s)
