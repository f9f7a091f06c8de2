"""``uwbnav plan MAP --start X,Y --goal NAME|X,Y [--png OUT] [--json]``: plan one route."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from uwbnav.cli import checks
from uwbnav.cli.maps import MAP_HELP, resolve_map
from uwbnav.errors import ConfigError, MapError


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("plan")
    p.add_argument("map", metavar="MAP", help=MAP_HELP)
    p.add_argument("--start", required=True, metavar="X,Y", help="start position in map metres")
    p.add_argument("--goal", required=True, metavar="NAME|X,Y", help="destination name or position")
    p.add_argument("--png", type=Path, metavar="OUT", help="draw map, inflation, path and waypoints")
    p.add_argument("--body-radius", type=float, metavar="M", help="walker body radius (default 0.25 m)")
    p.add_argument("--json", action="store_true", help="print the route as one JSON object")
    p.set_defaults(func=run)


def parse_xy(text: str, what: str) -> tuple[float, float]:
    """``"1.5,2"`` → ``(1.5, 2.0)``; MapError (exit 2) naming the option otherwise."""
    try:
        return checks.xy(f"--{what}", text)
    except ConfigError as e:
        raise MapError(str(e)) from None


def run(args: argparse.Namespace) -> int:
    """Plan and print; exit 1 (with the reason) when the goal cannot be reached."""
    import sys

    from uwbnav.planning import PlanningParams, RoutePlanner, load_map

    if args.png is not None:
        checks.output_file("--png", args.png)
    if args.body_radius is not None:
        checks.in_range("--body-radius", args.body_radius, 0.0, 1.0, "m")
    nav = load_map(resolve_map(args.map, ""))
    start = parse_xy(args.start, "start")
    try:
        goal = parse_xy(args.goal, "goal")
    except MapError:
        d = nav.destination(args.goal)  # not X,Y: a destination name (MapError lists the known ones)
        goal = (d.x_m, d.y_m)
    for what, (x, y) in (("start", start), ("goal", goal)):
        # A point off the map is a typo, not an unreachable goal: bad input, exit 2.
        if not (0.0 <= x - nav.origin_xy[0] <= nav.width_m and 0.0 <= y - nav.origin_xy[1] <= nav.height_m):
            raise MapError(
                f"--{what} ({x:.2f}, {y:.2f}) is outside the map {args.map} "
                f"({nav.origin_xy[0]:.1f}..{nav.origin_xy[0] + nav.width_m:.1f} x "
                f"{nav.origin_xy[1]:.1f}..{nav.origin_xy[1] + nav.height_m:.1f} m)"
            )
    params = PlanningParams() if args.body_radius is None else PlanningParams(body_radius_m=args.body_radius)
    planner = RoutePlanner(nav, params=params)
    result = planner.plan(start, goal)
    if args.png:
        from uwbnav.planning.drawing import draw_route

        draw_route(args.png, nav, planner.inflated, result)
    if args.json:
        print(json.dumps(result.to_dict()))
    elif result.reachable:
        print(
            f"route {result.length_m:.2f} m, {len(result.waypoints_xy)} waypoints, {result.expanded} cells expanded"
        )
        for i, (x, y) in enumerate(result.waypoints_xy):
            print(f"  {i}: {x:.2f}, {y:.2f}")
    if result.note:
        print(f"uwbnav plan: {result.note}", file=sys.stderr)
    return 0 if result.reachable else 1
