"""The alert outlives the arrival: someone who walks on after "arrived", toward something, hears it.

"Arrived" ends the trip's directions, but not the person's walk: one who did not take the
earcon in (a noisy corridor, a word lost to a cough) walks on into the furniture beyond the
goal, where nothing would say "Stop." any more. So for :attr:`~uwbnav.guidance.params.
GuidanceParams.arrived_watch_s` after the arrival is heard, the look-ahead goes on -- but only
once the person has had the time to stop on the earcon (a walker still stopping on it is doing
what it asked), and only for a walk on from where they were by then, beyond what the fixes
scatter by (the walk the fixes still show from before the stop, or their jitter at a goal by a
wall, is no reason to alert someone who stands). The watch ends once they are seen
standing: what they do after that is their own business.
"""

from __future__ import annotations

from uwbnav.guidance.rules.context import GuideContext, Out
from uwbnav.guidance.rules.lookahead import heading_run_m
from uwbnav.guidance.rules.pacing import safe_simple_delay_s, stop_dist_m
from uwbnav.guidance.trip_state import TripState
from uwbnav.guidance.voice import STOP_TONE


def start_watch(c: GuideContext, heard_t: float) -> None:
    """The arrival earcon is heard at ``heard_t``: watch the walk on from then."""
    c.trip.arrived_heard_t = heard_t
    c.trip.watch_alert_heard_t = None
    c.trip.watch_from = None


def watch_after_arrival(c: GuideContext, t: float, out: list[Out]) -> None:
    """After "arrived": the alert for someone still walking toward something (see the module)."""
    tr, m, p = c.trip, c.motion, c.p
    heard = tr.arrived_heard_t
    if c.state != TripState.ARRIVED or heard is None or not c.probe.known:
        return
    if t > heard + p.arrived_watch_s:
        tr.arrived_heard_t = None
        return
    if not (m.pos_fresh(t, p.lost_confirm_s) and m.heading_fresh(t, p.heading_stale_s)):
        return
    assert m.pos is not None and m.heading is not None
    # from a sound heard until the person stands on it: their stop reaction and the halt
    stop_s = safe_simple_delay_s(c) + p.halt_time_s
    last = tr.watch_alert_heard_t if tr.watch_alert_heard_t is not None else heard
    if t < last + stop_s:
        return  # still stopping on the earcon (or on the alert): that is what it asked
    if tr.watch_from is None:
        tr.watch_from = m.pos  # where they should stand by now
        return
    if not m.walking:
        if not m.maybe_walking:
            tr.arrived_heard_t = None  # seen standing: they took it in
        return
    if not m.beyond_scatter(tr.watch_from, m.pos):
        return
    if heading_run_m(c) < stop_dist_m(c):
        s = c.voice.say(t, "stop", out, tone=STOP_TONE)
        tr.watch_alert_heard_t = c.voice.heard_at(s)
        tr.watch_from = None
