"""``uwbnav replay SESSION.jsonl [MORE.jsonl ...] [--config PATH] [--map MAP] [--json] [--verify]``.

Runs a session log (or a plain range log) through the same Navigator the daemon builds from its
config, as fast as possible and deterministically, and prints what it produces. Rotated parts of
one session are given in order. With ``--json`` every event is one JSON line; spoken ones are
exactly ``{"t", "type": "say", "command", "text"}`` (docs/formats.md). ``--verify`` also compares the
spoken instructions with the ones the log recorded and exits 1 if they differ.

The config (and its map) default to the ones the session header recorded; ``--config`` and
``--map`` override them. A config or map whose contents differ from the recorded ones is refused
(exit 2) unless ``--allow-changed``: a replay on other files is not the run, so ``--verify`` must
not pass on one by accident. A plain range log has no header: give ``--config``. See
:mod:`uwbnav.cli.recorded`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from uwbnav.cli.maps import MAP_HELP
from uwbnav.cli.recorded import ALLOW_CHANGED_HELP
from uwbnav.records import Fix, Route, Say, Status


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "replay",
        description="Run a session log through the daemon's Navigator and print the events.",
    )
    p.add_argument("logs", nargs="+", metavar="SESSION.jsonl", help="session log (rotated parts in order)")
    p.add_argument(
        "--config",
        metavar="PATH",
        help="the daemon config to replay with (default: the one the session header recorded)",
    )
    p.add_argument("--map", metavar="MAP", help=f"replay on this map instead of the config's: {MAP_HELP}")
    p.add_argument("--allow-changed", action="store_true", help=ALLOW_CHANGED_HELP)
    p.add_argument("--json", action="store_true", help="JSON Lines on stdout")
    p.add_argument(
        "--verify", action="store_true", help="exit 1 unless the replay speaks what the log recorded"
    )
    p.set_defaults(func=run)


def _human(rec: object) -> str:
    if isinstance(rec, Say):
        return f"{rec.t:10.2f}  say     {rec.command}: {rec.text}"
    if isinstance(rec, Fix):
        ok = "valid" if rec.valid else "invalid"
        return f"{rec.t:10.2f}  fix     x={rec.x_m:.2f} y={rec.y_m:.2f} ({ok}, ±{rec.error_m:.2f} m)"
    if isinstance(rec, Route):
        return f"{rec.t:10.2f}  plan    {rec.goal}: {len(rec.waypoints)} waypoints, {rec.length_m:.1f} m ({rec.reason})"
    if isinstance(rec, Status):
        return f"{rec.t:10.2f}  status  {rec.source} {rec.state} {rec.detail}".rstrip()
    return f"{getattr(rec, 't', 0.0):10.2f}  {type(rec).__name__.lower()}"


def run(args: argparse.Namespace) -> int:
    """Replay and print; returns 0 (or 1 with --verify on a mismatch)."""
    from uwbnav.cli.maps import resolve_map
    from uwbnav.cli.recorded import check_same, map_sha256, read_header, recorded_path
    from uwbnav.daemon.config import load_config
    from uwbnav.daemon.session_replay import ReplayReport, replay, say_event
    from uwbnav.daemon.wiring import build_navigator
    from uwbnav.errors import ConfigError
    from uwbnav.planning import load_map

    def warn(msg: str) -> None:
        print(f"uwbnav replay: warning: {msg}", file=sys.stderr)

    first = args.logs[0]
    header = read_header(first)
    config = Path(args.config) if args.config else recorded_path(header, "config", first, "--config PATH")
    if config is None:
        raise ConfigError(f"{first}: no session header naming its config (a range log?); give --config PATH")
    cfg = load_config(config)
    # Differences are refused here; with --allow-changed the replay itself warns about them.
    check_same(header, "config", config, cfg.raw_sha256, first, allow_changed=args.allow_changed)
    map_path = resolve_map(args.map) if args.map else Path(cfg.map.path)
    nav = build_navigator(cfg, navmap=load_map(map_path) if args.map else None)
    map_hash = map_sha256(map_path, nav.navmap)
    check_same(header, "map", map_path, map_hash, first, allow_changed=args.allow_changed)
    if not args.config or not args.map:
        print(f"uwbnav replay: config {config}, map {map_path}", file=sys.stderr)

    rep = ReplayReport()
    out = sys.stdout
    for rec in replay(
        args.logs,
        nav,
        catalog=nav.catalog,
        lang=cfg.daemon.lang,
        map_loader=load_map,
        report=rep,
        warn=warn,
        config_sha256=cfg.raw_sha256,
        map_sha256=map_hash,
    ):
        if args.json:
            d = say_event(rec) if isinstance(rec, Say) else rec.to_dict()
            out.write(json.dumps(d, ensure_ascii=False) + "\n")
        else:
            out.write(_human(rec) + "\n")
    out.flush()
    print(
        f"uwbnav replay: {rep.lines} lines, {rep.inputs} inputs, {rep.ticks} ticks, {rep.outputs} events, "
        f"{len(rep.replayed_says)} spoken, {len(rep.skipped)} skipped",
        file=sys.stderr,
    )
    if args.verify:
        if rep.says_match:
            print(
                f"uwbnav replay: spoken instructions match the log ({len(rep.recorded_says)})",
                file=sys.stderr,
            )
            return 0
        print(
            f"uwbnav replay: MISMATCH: {_first_difference(rep.recorded_says, rep.replayed_says)}",
            file=sys.stderr,
        )
        return 1
    return 0


def _first_difference(recorded: list[dict], replayed: list[dict]) -> str:
    for i, (a, b) in enumerate(zip(recorded, replayed, strict=False)):
        if a != b:
            return f"instruction {i}: recorded {a}, replayed {b}"
    if len(recorded) != len(replayed):
        return f"recorded {len(recorded)} instructions, replayed {len(replayed)}"
    return "none"
