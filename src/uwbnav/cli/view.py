"""``uwbnav view SESSION.jsonl``: watch a recorded session in the status page.

The page (the same one the daemon serves live) plays the session with play/pause/seek/speed.
Loopback only unless ``--allow-remote`` with a token (``--token`` or ``$UWBNAV_STATUS_TOKEN``).

The floor plan is the one the session was recorded with: the header's config (its map, heading
offset and body radius), or ``--config`` / ``--map``; a file that is missing or differs from the
recorded one is exit 2 (``--allow-changed`` draws a changed one anyway). See
:mod:`uwbnav.cli.recorded`.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
from pathlib import Path
from typing import Any

from uwbnav.cli.maps import MAP_HELP
from uwbnav.cli.recorded import ALLOW_CHANGED_HELP

DEFAULT_PORT = 8766  # next to the daemon's page, so both can run on one machine


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "view",
        description="Serve a session log in the read-only status page and print its address.",
    )
    p.add_argument("session", metavar="SESSION.jsonl", help="a session log (or a range log)")
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--map",
        metavar="MAP",
        help=f"draw this map (floor plan, anchors, destinations): {MAP_HELP}; default: the recorded one",
    )
    src.add_argument(
        "--config", metavar="PATH", help="draw the map of this daemon config; default: the recorded one"
    )
    p.add_argument("--allow-changed", action="store_true", help=ALLOW_CHANGED_HELP)
    p.add_argument("--host", default="127.0.0.1", help="listen address (default 127.0.0.1)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"TCP port, 0 = any free (default {DEFAULT_PORT})"
    )
    p.add_argument(
        "--token",
        default=os.environ.get("UWBNAV_STATUS_TOKEN"),
        help="access token (default $UWBNAV_STATUS_TOKEN); required with --allow-remote",
    )
    p.add_argument("--allow-remote", action="store_true", help="allow a non-loopback --host (needs a token)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the session and the map, serve them until Ctrl-C."""

    def warn(msg: str) -> None:
        print(f"uwbnav view: warning: {msg}", file=sys.stderr)

    from uwbnav.cli.checks import in_range
    from uwbnav.web.replay import load_session, serve_session

    in_range("--port", args.port, 0, 65535)
    records = load_session(args.session, warn=warn)
    map_path, config_path = drawn_files(args, warn)
    map_info, map_desc = page_map(map_path, config_path)

    def ready(server) -> None:
        t0, t1 = records[0]["t"], records[-1]["t"]
        print(
            f"uwbnav view: {args.session}: {len(records)} records, {t1 - t0:.1f} s, map: {map_desc}; "
            f"serving {server.url} (Ctrl-C to stop)",
            flush=True,
        )

    asyncio.run(
        serve_session(
            records,
            map_info,
            host=args.host,
            port=args.port,
            token=args.token,
            allow_remote=args.allow_remote,
            on_ready=ready,
        )
    )
    return 0


def page_map(map_path: Path | None, config_path: Path | None) -> tuple[dict[str, Any], str]:
    """The page's map payload: from the config's map and the values the daemon ran with, else
    from the map file alone (the page module takes plain values, never the daemon's config)."""
    from uwbnav.web.replay import load_map_info

    if config_path is None:
        return load_map_info(map_path)
    from uwbnav.daemon.config import load_config

    cfg = load_config(config_path)
    return load_map_info(
        Path(cfg.map.path),
        heading_offset_deg=float(cfg.imu.heading_offset_deg),
        planning=cfg.params.get("planning"),
    )


def drawn_files(args: argparse.Namespace, warn) -> tuple[Path | None, Path | None]:
    """``(map, config)`` to draw (at most one set): the flags', else the session header's, checked."""
    from uwbnav.cli.maps import resolve_map
    from uwbnav.cli.recorded import check_same, map_sha256, read_header, recorded_path
    from uwbnav.daemon.config import load_config

    header = read_header(args.session)
    allow = args.allow_changed
    if args.map:
        map_path = resolve_map(args.map)
        check_same(
            header, "map", map_path, map_sha256(map_path), args.session, allow_changed=allow, warn=warn
        )
        return map_path, None
    config = (
        Path(args.config)
        if args.config
        else recorded_path(header, "config", args.session, "--config PATH or --map MAP")
    )
    if config is not None:
        cfg = load_config(config)
        check_same(header, "config", config, cfg.raw_sha256, args.session, allow_changed=allow, warn=warn)
        mp = cfg.map.path
        check_same(header, "map", mp, map_sha256(mp), args.session, allow_changed=allow, warn=warn)
        return None, config
    map_path = recorded_path(header, "map", args.session, "--map MAP")
    if map_path is not None:
        check_same(
            header, "map", map_path, map_sha256(map_path), args.session, allow_changed=allow, warn=warn
        )
        return map_path, None
    if header is None:
        warn(
            f"{args.session}: no session header (a range log?), so no floor plan; give --map MAP to draw one"
        )
    return None, None
