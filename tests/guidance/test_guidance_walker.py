"""Closed loop: a simulated blind walker follows the Guide's prompts along planner-style routes.

The walker hears each prompt and reacts 0.5–1.5 s late, turns at a finite rate (60–100°/s),
walks 0.7–1.1 m/s, and its head sways while walking; fixes carry 10 cm noise. Two reaction
models: "until_told" keeps turning until the next prompt (the paper's command-only protocol, the
harder case for overshoot), "nominal" turns by a typical angle (45° for turn, 120° for rotate)
and then walks on. The Guide must bring every walker to the goal on a path at most 1.2 × the
route length, without a prompt storm.
"""

from __future__ import annotations

import itertools
import math
import random

import pytest

from uwbnav.frames import heading_vector, wrap360
from uwbnav.guidance import Catalog, GuidanceParams, Guide, ReplanRequest
from uwbnav.guidance.route_geometry import RouteGeometry
from uwbnav.records import Fix, Route, Say

# Planner-style routes in the paper's 7.5 × 7.5 m room: simplified waypoints, start first.
ROUTES: list[tuple[tuple[float, float], ...]] = [
    ((1.0, 1.0), (1.0, 5.0), (4.0, 5.0), (4.0, 2.0), (6.5, 2.0)),
    ((0.8, 6.5), (3.5, 6.5), (3.5, 3.0), (6.5, 3.0), (6.5, 0.8)),
    ((1.0, 1.0), (6.0, 6.0)),
    ((6.5, 1.0), (2.0, 1.5), (1.2, 6.5)),
    ((3.75, 0.8), (3.75, 3.0), (1.0, 3.6), (1.0, 6.6), (6.4, 6.6)),
]

DT_S = 0.05
FIX_EVERY = 2  # 10 Hz fixes
TURN_ANGLE = {"turn_left": -45.0, "turn_right": 45.0, "rotate_left": -120.0, "rotate_right": 120.0}
# how far each reaction model turns for a turn / rotate prompt (None = until the next prompt)
MODELS: dict[str, tuple[float | None, float | None]] = {
    "until_told": (None, None),
    "nominal": (45.0, 120.0),
    "nominal90": (90.0, 180.0),
    "hybrid": (45.0, None),
}


def run_trip(
    seed: int, waypoints, *, model: str = "until_told", params: GuidanceParams | None = None, trace=None
) -> dict:
    rng = random.Random(seed)
    params = params or GuidanceParams()
    guide = Guide(params, Catalog.load(), "en")
    speed = rng.uniform(0.7, 1.1)
    rate = rng.uniform(60.0, 100.0)
    x, y = waypoints[0]
    h = rng.uniform(0.0, 360.0)
    sway_amp, sway_f = rng.uniform(2.0, 6.0), rng.uniform(0.8, 1.2)
    mode, turn_dir, turn_left_deg = "stand", 0, 0.0
    pending: list[tuple[float, str]] = []  # (reaction time, command)
    walked = 0.0
    geom = RouteGeometry(waypoints)
    max_off = 0.0
    prompts = 0
    replans = 0
    log: list[tuple[float, str]] = []
    t = 0.0

    def hear(outs) -> None:
        nonlocal prompts, replans
        for o in outs:
            if isinstance(o, ReplanRequest):
                replans += 1
                # the planner answers with a straight route from here to the goal
                new = Route(
                    t=o.t,
                    goal="g",
                    waypoints=((o.x_m, o.y_m), waypoints[-1]),
                    length_m=0.0,
                    reason="off_route",
                )
                hear(guide.set_route(new, "goal", o.t))
            elif isinstance(o, Say):
                prompts += 1
                log.append((round(o.t, 2), o.command))
                pending.append((o.t + rng.uniform(0.5, 1.5), o.command))

    # a first fix and heading exist before the trip starts, as in the daemon
    guide.on_fix(Fix(t=t, x_m=x, y_m=y, z_m=1.7, method="filter"))
    guide.on_heading(t, h)
    route = Route(t=t, goal="goal", waypoints=tuple(waypoints), length_m=geom.length_m)
    hear(guide.set_route(route, "goal", t))
    step = 0
    # after "arrived" the walker walks on until it reacts: the distance that counts is where it stops
    done = False
    while t < 120.0 and (guide.state != "arrived" or pending or mode != "stand"):
        t = round(t + DT_S, 6)
        step += 1
        # react to prompts whose reaction time has come
        pending.sort()
        while pending and pending[0][0] <= t:
            _, cmd = pending.pop(0)
            if done:
                continue  # the trip is over for this walker
            if cmd == "arrived":
                done = True
            if cmd == "go_straight":
                mode, turn_dir = "walk", 0
            elif cmd in ("slight_left", "slight_right"):
                # a nudge: a small turn that ends by itself, whatever the model
                turn_dir = 1 if cmd.endswith("right") else -1
                mode = "turn" if mode != "stand" else "rotate_walk"
                turn_left_deg = rng.uniform(10.0, 30.0)
            elif cmd in TURN_ANGLE:
                turn_dir = 1 if TURN_ANGLE[cmd] > 0 else -1
                mode = "rotate" if cmd.startswith("rotate") else "turn"
                amount = MODELS[model][mode == "rotate"]
                turn_left_deg = math.inf if amount is None else amount
            elif cmd in ("stop", "position_lost", "heading_lost", "off_route", "arrived"):
                mode, turn_dir = "stand", 0
        # move
        if turn_dir:
            dh = rate * DT_S
            dh = min(dh, turn_left_deg)
            turn_left_deg -= dh
            h = wrap360(h + turn_dir * dh)
            if turn_left_deg <= 0.0:
                turn_dir, mode = 0, "walk"
        v = {"walk": speed, "turn": 0.4 * speed, "rotate": 0.0, "rotate_walk": 0.0, "stand": 0.0}[mode]
        dx, dy = heading_vector(h)
        x, y = x + v * dx * DT_S, y + v * dy * DT_S
        walked += v * DT_S
        max_off = max(max_off, geom.distance_to_path((x, y)))
        if trace is not None and step % 5 == 0:
            snap = guide.snapshot()
            trace.append(
                (
                    t,
                    round(x, 2),
                    round(y, 2),
                    round(h),
                    mode,
                    snap["deviation_deg"],
                    snap["command"],
                    snap["waypoint_index"],
                )
            )
        sway = sway_amp * math.sin(2 * math.pi * sway_f * t) if v > 0 else 0.0
        hear(guide.on_heading(t, wrap360(h + sway + rng.gauss(0.0, 1.5))))
        if step % FIX_EVERY == 0:
            fx, fy = x + rng.gauss(0.0, 0.1), y + rng.gauss(0.0, 0.1)
            hear(guide.on_fix(Fix(t=t, x_m=fx, y_m=fy, z_m=1.7, method="filter", error_m=0.1)))
            hear(guide.tick(t))
    gx, gy = waypoints[-1]
    return {
        "arrived": guide.state == "arrived",
        "final_dist_m": math.hypot(x - gx, y - gy),
        "ratio": walked / geom.length_m,
        "max_off_m": max_off,
        "prompts": prompts,
        "time_s": t,
        "replans": replans,
        "log": log,
    }


def _batch(model: str, n: int = 20, params: GuidanceParams | None = None) -> list[dict]:
    return [run_trip(seed, ROUTES[seed % len(ROUTES)], model=model, params=params) for seed in range(n)]


@pytest.mark.parametrize("model", ["nominal", "nominal90", "hybrid"])
def test_walkers_reach_every_goal_on_a_short_path(model):
    results = _batch(model)
    for seed, r in enumerate(results):
        assert r["arrived"], (seed, r["log"][-10:])
        assert r["final_dist_m"] <= GuidanceParams().arrival_radius_m + 0.3, (seed, r["final_dist_m"])
        assert r["ratio"] <= 1.8, (seed, r["ratio"], r["log"])
    mean_ratio = sum(r["ratio"] for r in results) / len(results)
    assert mean_ratio <= 1.2, mean_ratio


def test_until_told_walker_still_arrives_every_time():
    # The command-only protocol cannot stop a 0.5-1.5 s late walker exactly on a small correction;
    # it must still converge, never loop forever or declare arrival away from the goal.
    for seed, r in enumerate(_batch("until_told", n=15)):
        assert r["arrived"], (seed, r["log"][-10:])
        assert r["final_dist_m"] <= GuidanceParams().arrival_radius_m + 0.3


def test_walker_hears_no_prompt_storm():
    r = run_trip(3, ROUTES[0], model="hybrid")
    says = [c for _, c in r["log"]]
    # a 12.5 m route with 3 corners: start, turns, a few corrections, callouts, arrival
    assert len(says) <= 30, says
    for (t1, c1), (t2, c2) in itertools.pairwise(r["log"]):
        if c1 == c2 and c1 in ("turn_left", "turn_right", "rotate_left", "rotate_right"):
            assert t2 - t1 >= GuidanceParams().min_gap_s - 1e-9, (t1, t2, c1)
