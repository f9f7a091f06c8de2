"""How long and how far things take for this person: the figures safety and timing rest on.

Each is from what has been measured of this person (their reaction delays and pace, learnt by
:class:`~uwbnav.guidance.reaction.ReactionEstimator`) and falls back to a cautious prior until
it is known: a late stop is a collision, an early one only a pause.
"""

from __future__ import annotations

from uwbnav.guidance.rules.context import GuideContext
from uwbnav.guidance.voice import ARRIVAL_TONE, STOP_TONE


def pace_mps(c: GuideContext) -> float:
    """The pace to keep safe at: the user's learnt cruising speed, or a brisk walk until learnt."""
    r = c.reaction
    return r.speed_mps if r.speed_learnt else max(r.speed_mps, c.p.brisk_mps)


def safe_simple_delay_s(c: GuideContext) -> float:
    """The stop reaction safety counts on: the person's own once measured, a slow one before.

    Until two of their reactions have been seen nothing says this person is not one of the
    slow ones (people react 0.5–2 s late), and a stop that lands late is a collision.
    """
    r = c.reaction
    if len(r.samples) >= 2:
        return r.simple_delay_s
    return max(r.simple_delay_s, r.simple_share_now * c.p.safe_delay_prior_s)


def slow_stop_landed_s(c: GuideContext) -> float:
    """From a "Stop." heard until even a slow stop on it has landed and settled."""
    return safe_simple_delay_s(c) + c.p.halt_time_s + c.p.halt_settle_s


def setting_off(c: GuideContext, t: float) -> bool:
    """Sent off and not yet measured walking, but they may well be moving already."""
    go = c.steer.go_heard_t
    return go is not None and not c.motion.walking and t >= go + 0.5 * c.reaction.delay_s


def speed_now(c: GuideContext, t: float) -> float:
    """The speed to time prompts by: measured while walking, their pace while setting off."""
    m = c.motion
    if m.walking:
        return m.speed_mps
    return pace_mps(c) if setting_off(c, t) else 0.0


def stop_dist_m(c: GuideContext, *, margin: bool = True) -> float:
    """How far the user walks before a "Stop." said now has them standing.

    With ``margin`` the time :attr:`~uwbnav.guidance.params.GuidanceParams.stop_margin_s` on top
    (the look-ahead of a straight walk); without it the bare stop (a walking turn's sweep).
    """
    v = max(c.motion.speed_mps, pace_mps(c))
    return v * (_stop_s(c) + c.p.stop_margin_s if margin else _stop_s(c))


def _stop_s(c: GuideContext) -> float:
    """From a "Stop." said now until the user stands: the alert, a safe reaction, the halt."""
    return c.voice.length_s("stop", tone=STOP_TONE) + safe_simple_delay_s(c) + c.p.halt_time_s


#: how many times the walk off may settle for less room (its tables below have this many steps)
MOST_RELAXED = 2


def relax_level(c: GuideContext) -> int:
    """How far the walk off has settled for less room: a step every ``relax_every`` looks without a way."""
    return min(c.steer.orient_tries // c.p.relax_every, MOST_RELAXED)


def walk_off_m(c: GuideContext) -> float:
    """A standing user sent off must have this much clear walk: until a "Stop." could land.

    Relaxed a step after repeated tries without a way: standing for ever is no guidance, and
    the look-ahead still guards the walk. (Insisting on the look-ahead's full distance here
    turned a quarter of the lab trips into timeouts in tight spots: 73 % -> 46 %, seed 1.)
    """
    p = c.p
    relax = (1.0, 0.85, 0.7)[relax_level(c)]
    full = pace_mps(c) * (_stop_s(c) + p.walk_off_s)
    return max(p.go_min_m, relax * full)


def chime_endable_deg(c: GuideContext, rate_dps: float) -> float:
    """How far a turn at ``rate_dps`` goes on after a chime said now: its airtime and a simple reaction."""
    r = c.reaction
    return rate_dps * (c.voice.chime_length_s() + r.simple_share_now * r.delay_s)


def least_rotation_deg(c: GuideContext) -> float:
    """The smallest turn on the spot a chime can end: the turning rate over a simple reaction."""
    return chime_endable_deg(c, c.reaction.rotate_dps) + c.p.rotation_floor_extra_deg


def arrival_lead_s(c: GuideContext, t: float, *, typical: bool = False) -> float:
    """From ``t`` until a walker told "arrived" now stops walking (halting not included).

    With ``typical``, by the person's expected stop reaction (their own, or the prior) rather
    than a slow one: where walking on for a slow stop is clear as well.

    The earcon waits for a phrase still playing (unless it cuts it), and the stop on it is a
    simple reaction: this person's own once measured, a slow one before. (Timed by the slower
    of it and their choice reaction, people who stop faster than they choose stopped short:
    simulated stress people, "arrived" too far from the goal 11 -> 6 in 200 office trips and
    4 -> 1 in 100 clinic trips, no collision more; one who does not stop on it still hears
    the alert, :mod:`uwbnav.guidance.rules.after_arrival`.)
    """
    heard_in = c.voice.heard_in_s(t, "arrived", tone=ARRIVAL_TONE, destination=c.trip.dest)
    return heard_in + (c.reaction.simple_delay_s if typical else safe_simple_delay_s(c))
