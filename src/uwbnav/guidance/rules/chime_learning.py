"""Learning from a turn the chime ended: the person's simple reaction delay and turning rate."""

from __future__ import annotations

from uwbnav.frames import wrap180
from uwbnav.guidance.rules.context import GuideContext

#: a turn still moving this long after its chime was heard is not a reaction to it (s)
REACTION_WINDOW_S = 3.0
#: a turn on the spot teaches a turning rate only when it lasted and turned this much
MIN_TURN_S = 0.3
MIN_TURN_DEG = 20.0
#: a turn on the spot that came to rest this far short of where its chime was timed to end it
#: was stopped by the person (their own amount ran out), not by the chime: its end says nothing
#: of their reaction. A chime-ended turn lands within ~18° (sd) of its target; taken as a
#: reaction, such an early stop read the default person's simple delay as half their choice
#: delay, so later chimes came late and turns landed 20-40° past
SHORT_OF_TARGET_DEG = 30.0


def watch_chime_reaction(c: GuideContext, t: float) -> None:
    """Learn from a turn the chime ended: the simple reaction delay and the turning rate.

    From the chime heard until the heading stops moving (over a short window, not the
    smoothed rate, which lags half a second): the simple delay; the fastest rate seen meanwhile
    is the person's turning rate on the spot.
    """
    st, p = c.steer, c.p
    ch = st.chime_heard
    if ch is None:
        return
    heard, sign, choice_s = ch
    rate = sign * c.motion.rate_over_dps(p.stop_window_s)
    if t < heard:
        return
    if t - heard > REACTION_WINDOW_S:
        st.chime_heard = None
        return
    if rate < p.stopped_dps:
        st.chime_heard = None
        t_stop = t - p.stop_window_s / 2.0
        if st.chime_turn is None or c.motion.heading is None:
            c.reaction.on_simple_reaction(t_stop - heard, choice_s)
            return
        t0, h0, asked = st.chime_turn
        turned = sign * wrap180(c.motion.heading - h0)
        if turned >= asked - SHORT_OF_TARGET_DEG:
            c.reaction.on_simple_reaction(t_stop - heard, choice_s)
        if t_stop - t0 > MIN_TURN_S and turned > MIN_TURN_DEG:
            c.reaction.on_rotation(turned / (t_stop - t0))  # people turn at a steady rate


def still_for(c: GuideContext, t: float) -> float:
    """How long the heading has not moved, judged over a short window (the smoothed rate lags)."""
    st, p = c.steer, c.p
    if abs(c.motion.rate_over_dps(p.stop_window_s)) >= p.stopped_dps:
        st.still_t = None
        return 0.0
    if st.still_t is None:
        st.still_t = t
    return t - st.still_t
