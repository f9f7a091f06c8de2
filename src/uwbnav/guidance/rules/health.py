"""Position or direction lost, and back: the only other reason besides danger for "Stop."."""

from __future__ import annotations

from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.pacing import slow_stop_landed_s
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import STOP_TONE


def loss_reason(c: GuideContext, t: float) -> str | None:
    """``"position"`` or ``"heading"`` when that input is too old to steer by, else ``None``."""
    p, m = c.p, c.motion
    if m.fix_t is None or t - m.fix_t > p.stale_fix_s:
        return "position"
    if m.pos_t is None or t - m.pos_t > p.lost_confirm_s:
        return "position"
    if not m.heading_fresh(t, p.heading_stale_s):
        return "heading"
    return None


def check_health(c: GuideContext, t: float, out: list[Out]) -> None:
    """Enter LOST (and say so once, then every ``lost_repeat_s``), or leave it once confirmed back."""
    if not c.active:
        return
    tr = c.trip
    reason = loss_reason(c, t)
    if c.state.navigating:
        if reason is not None:
            c.state = TripState.LOST
            tr.lost_reason = reason
            tr.lost_said_t = t
            tr.arrive_run = 0
            c.reset_steering()
            if (c.motion.maybe_walking or c.motion.walking) and not alert_in_hand(c, t):
                # walking: the alert first, which stops them a second sooner than the words
                # (not again if one said just now is still being acted on: the look-ahead
                # counts the walk since the last fix and often stops them before this)
                c.voice.say(t, "stop", out, tone=STOP_TONE)
            c.voice.say(t, f"{reason}_lost", out)
        return
    if reason is None:
        if tr.lost_reason == "heading" or c.motion.valid_run >= c.p.resume_confirm_fixes:
            back = f"{tr.lost_reason}_back"
            tr.lost_reason = None
            c.to_orient()
            tr.prev_remaining = None
            c.voice.say(t, back, out)
        return
    if reason != tr.lost_reason or t - tr.lost_said_t >= c.p.lost_repeat_s:
        tr.lost_reason = reason
        tr.lost_said_t = t
        c.voice.say(t, f"{reason}_lost", out)


def alert_in_hand(c: GuideContext, t: float) -> bool:
    """The alert was said so recently that even a slow stop on it has not landed yet."""
    return c.voice.since("stop", t) < c.voice.length_s("stop", tone=STOP_TONE) + slow_stop_landed_s(c)
