"""The guide learns the user's reaction delay and walking speed online."""

from __future__ import annotations

import random

import pytest

from uwbnav.guidance import Catalog, GuidanceParams, Guide
from uwbnav.guidance.reaction import ReactionEstimator
from uwbnav.records import Fix, Route, Say


def _turn_after(
    est: ReactionEstimator,
    t0: float,
    delay_s: float,
    sign: int = 1,
    rate_dps: float = 60.0,
    h0: float = 0.0,
    noise_deg: float = 0.0,
    rng: random.Random | None = None,
) -> float | None:
    """Prompt at t0; the user starts turning at t0 + delay_s; 20 Hz headings until a sample is taken."""
    est.prompted(t0, sign, h0, turning=False)
    got = None
    t = t0
    while t < t0 + 4.0 and got is None:
        t = round(t + 0.05, 6)
        turned = max(0.0, t - t0 - delay_s) * rate_dps
        n = rng.gauss(0.0, noise_deg) if rng else 0.0
        got = est.on_heading(t, h0 + sign * min(turned, 60.0) + n)
    return got


@pytest.mark.parametrize("delay_s", [0.5, 0.9, 1.4])
def test_one_sample_measures_the_delay_to_the_turn_onset(delay_s: float) -> None:
    est = ReactionEstimator()
    got = _turn_after(est, 10.0, delay_s, sign=-1, rate_dps=50.0)
    assert got == pytest.approx(delay_s, abs=0.06)


def test_the_estimate_converges_to_a_fast_user_from_the_prior() -> None:
    est = ReactionEstimator(prior_s=1.0)
    rng = random.Random(3)
    assert est.delay_s == 1.0
    for i in range(9):
        _turn_after(
            est,
            10.0 * i,
            rng.uniform(0.55, 0.75),
            sign=1 if i % 2 else -1,
            rate_dps=rng.uniform(45, 70),
            noise_deg=1.5,
            rng=rng,
        )
    assert est.delay_s == pytest.approx(0.65, abs=0.12)


def test_one_odd_sample_barely_moves_the_estimate() -> None:
    est = ReactionEstimator()
    for i in range(5):
        _turn_after(est, 10.0 * i, 1.3)
    before = est.delay_s
    _turn_after(est, 60.0, 0.45)  # a head glance just after the prompt
    assert abs(est.delay_s - before) < 0.05


def test_no_sample_from_a_prompt_said_while_turning_not_carried_out_or_turned_the_other_way() -> None:
    est = ReactionEstimator()
    est.prompted(0.0, 1, 0.0, turning=True)
    assert est.on_heading(1.0, 30.0) is None
    est.prompted(5.0, 1, 0.0, turning=False)
    assert est.on_heading(6.0, -30.0) is None  # the wrong way: not this prompt
    assert est.on_heading(9.5, 40.0) is None  # far too late: expired
    est.prompted(10.0, -1, 0.0, turning=False)
    est.prompted(10.2, 0, 0.0, turning=False)  # "go straight" said: the turn prompt is superseded
    assert est.on_heading(11.0, 330.0) is None
    assert list(est.samples) == [] and est.delay_s == est.prior_s


def test_cruising_speed_follows_walking_only() -> None:
    est = ReactionEstimator(prior_speed_mps=0.7)
    t = 0.0
    for _ in range(100):
        t += 0.1
        est.on_speed(t, 1.0)
    assert est.speed_mps == pytest.approx(1.0, abs=0.02)
    for _ in range(100):
        t += 0.1
        est.on_speed(t, 0.05)  # standing: not a walking speed
    assert est.speed_mps == pytest.approx(1.0, abs=0.02)


def test_the_guide_learns_the_delay_from_when_its_prompt_was_heard() -> None:
    """The delay is measured from the end of the phrase, not from when it was decided."""
    params = GuidanceParams()
    g = Guide(params, Catalog.load(), "en")
    g.on_fix(Fix(t=0.0, x_m=0.0, y_m=0.0, z_m=1.7, method="filter", error_m=0.1))
    g.on_heading(0.0, 0.0)
    route = Route(t=0.0, goal="g", waypoints=((0.0, 0.0), (-6.0, 0.0)), length_m=6.0)  # due west
    out = g.set_route(route, "Goal", 0.0)
    says = [o for o in out if isinstance(o, Say)]
    assert says[0].command in ("turn_left", "rotate_left")
    heard = g.voice.heard_at(says[0])
    assert heard > 0.5  # it takes its time to say
    t, h = 0.0, 0.0
    while t < heard + 3.0:
        t = round(t + 0.05, 6)
        if t > heard + 0.6:
            h = max(h - 70.0 * 0.05, -90.0)  # a quick user: turning 0.6 s after hearing it
        g.on_heading(t, h % 360.0)
        if round(t * 20) % 2 == 0:
            g.on_fix(Fix(t=t, x_m=0.0, y_m=0.0, z_m=1.7, method="filter", error_m=0.1))
    assert list(g.reaction.samples) == [pytest.approx(0.6, abs=0.08)]
    assert g.reaction.delay_s < 1.0  # below the prior


def test_the_simple_reaction_share_is_learnt_from_chimes() -> None:
    r = ReactionEstimator(prior_s=1.0)
    assert r.simple_share_now == pytest.approx(0.8)  # the prior: simple reactions are quicker
    for _ in range(5):
        r.on_simple_reaction(0.6, 1.0)
    assert r.simple_share_now == pytest.approx(0.6)
    r.on_simple_reaction(5.0, 1.0)  # not a reaction: ignored
    assert r.simple_share_now == pytest.approx(0.6)


def test_speed_is_learnt_only_after_a_sustained_walk():
    r = ReactionEstimator(prior_speed_mps=0.7)
    for i in range(10):  # one second of setting off: not yet this user's pace
        r.on_speed(i * 0.1, 0.5)
    assert not r.speed_learnt and r.speed_mps == 0.7
    for i in range(10, 30):
        r.on_speed(i * 0.1, 1.0)
    assert r.speed_learnt and r.speed_mps == pytest.approx(1.0)
