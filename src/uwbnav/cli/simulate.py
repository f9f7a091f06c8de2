"""`uwbnav simulate` (placeholder until its issue lands)."""

from __future__ import annotations

import argparse

from uwbnav.errors import UnsupportedError


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("simulate", help="(not built yet)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    raise UnsupportedError("uwbnav simulate is not built yet")
