"""TURN: a turn is being carried out (on the spot, or walking at a corner); the chime ends it.

The chime is given when the *measured* heading, turning on at the measured rate for the
chime's airtime plus the person's simple reaction delay, reaches the target
(:class:`~uwbnav.guidance.turn_watch.TurnWatch`). A turn not taken in, the wrong way round or
settled short of or past the target is looked at again from where the person faces.
"""

from __future__ import annotations

from uwbnav.guidance.deviation import SLIGHT_LEFT, SLIGHT_RIGHT, TURN_LEFT, TURN_RIGHT
from uwbnav.guidance.rules.chime_learning import still_for
from uwbnav.guidance.rules.context import NEG_INF, GuideContext, Out
from uwbnav.guidance.rules.prompts import send_off
from uwbnav.guidance.trip_state import TripState

#: turns a person may carry out by their own amount and walk on from (no chime needed)
_WALK_ON_TURNS = (TURN_LEFT, TURN_RIGHT, SLIGHT_LEFT, SLIGHT_RIGHT)


def step(c: GuideContext, t: float, out: list[Out]) -> None:
    """Watch the turn; chime at its end, or hand back to ORIENT or WALK (module docstring)."""
    m, p, st = c.motion, c.p, c.steer
    w = st.watch
    assert w is not None and m.heading is not None
    # the chime is acted on a simple reaction after it is heard: this turn's own delay (its
    # start, measured) times the person's simple-to-choice share (learnt from earlier chimes)
    own = w.delay_s if w.delay_s is not None else c.reaction.delay_s
    lead = c.voice.chime_heard_in_s(t) + c.reaction.simple_share_now * own
    floor = 0.0 if w.walking else c.reaction.rotate_dps
    verdict = w.step(
        t,
        m.heading,
        m.rate_dps,
        still_for(c, t),
        lead_s=lead,
        margin_deg=p.chime_margin_deg,
        start_s=p.turn_start_s,
        rate_floor_dps=floor,
        react_s=c.reaction.delay_s,
    )
    if verdict == "wait":
        if not w.walking and m.walking and w.command in _WALK_ON_TURNS:
            st.watch = None  # they turned by their own amount and set off: guide the walk
            c.state = TripState.WALK
        return
    if verdict == "chime":
        if w.remaining_deg(m.heading) < -p.go_deg:
            c.to_orient()  # well past the way: look again from where they face
            return
        if w.walking:
            send_off(c, t, out, spoken=False)
            return
        # on the spot: stop turning here; the walk off follows in words once checked
        s = c.voice.chime(t, out, walking=False)
        heard = c.voice.heard_at(s)
        if w.delay_s is not None and w.started_t is not None:
            st.chime_heard = (heard, w.sign, w.delay_s)
            st.chime_turn = (w.started_t, w.start_deg, w.total_deg)
        c.to_orient()
        st.quiet_until = heard + c.reaction.simple_delay_s + p.halt_settle_s
        return
    # not taken in, turning the wrong way, or stopped short of or past the target: the turn
    # has been acted on (or will not be), so the next prompt may come at once -- someone who
    # turned on the spot and hears nothing walks on by themselves after a few seconds
    st.quiet_until = NEG_INF
    if verdict == "settled" and m.walking:
        st.watch = None
        c.state = TripState.WALK
    else:
        c.to_orient()
