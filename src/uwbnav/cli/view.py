"""``uwbnav view SESSION.jsonl``: watch a recorded session in the status page.

The page (the same one the daemon serves live) plays the session with play/pause/seek/speed.
Loopback only unless ``--allow-remote`` with a token (``--token`` or ``$UWBNAV_STATUS_TOKEN``).
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys

from uwbnav.web.replay import load_map_info, load_session, serve_session

DEFAULT_PORT = 8766  # next to the daemon's page, so both can run on one machine


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "view",
        help="watch a recorded session in the status page (play/pause/seek/speed)",
        description="Serve a session log in the read-only status page and print its address.",
    )
    p.add_argument("session", metavar="SESSION.jsonl", help="a session log (or a range log)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--map", metavar="MAP.yaml", help="draw this map (floor plan, anchors, destinations)")
    src.add_argument("--config", metavar="PATH", help="draw the map of this daemon config")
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

    in_range("--port", args.port, 0, 65535)
    records = load_session(args.session, warn=warn)
    map_path, page = args.map, {}
    if args.config:
        from uwbnav.daemon.config import load_config

        cfg = load_config(args.config)
        map_path = cfg.map.path
        page = {
            "heading_offset_deg": float(cfg.imu.heading_offset_deg),
            "planning": cfg.params.get("planning"),
        }
    map_info, map_desc = load_map_info(map_path, **page)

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
