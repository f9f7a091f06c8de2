"""HALT: "Stop." was said for danger; once the user stands, a route from where they stand.

A "Stop." not taken in (a word lost to noise) or not acted on -- still walking toward something
once even a slow stop would have landed -- is said again.
"""

from __future__ import annotations

from uwbnav.guidance.actions import ReplanRequest
from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.lookahead import danger_ahead
from uwbnav.guidance.rules.pacing import slow_stop_landed_s
from uwbnav.guidance.rules.prompts import halt


def step(c: GuideContext, t: float, out: list[Out]) -> None:
    """Repeat an unheeded "Stop.", or once they stand ask for a route from there."""
    m, p = c.motion, c.p
    h = c.steer.halt_heard_t
    if h is None:
        c.to_orient()
        return
    landed = h + slow_stop_landed_s(c)
    if t >= landed and (m.walking or m.may_walk_into_danger) and danger_ahead(c, t):
        halt(c, t, out)
        return
    ready = t >= h + c.reaction.simple_delay_s + p.halt_settle_s and not m.walking
    if not ready and t < h + c.reaction.delay_s + p.stand_wait_s:
        return
    c.steer.halt_heard_t = None
    pos = m.stand_xy or m.pos
    c.to_orient()
    if pos is not None:
        out.append(ReplanRequest(t=t, x_m=pos[0], y_m=pos[1], reason="stopped"))
