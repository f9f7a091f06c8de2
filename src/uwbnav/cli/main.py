"""Entry point of the ``uwbnav`` command.

Exit codes (docs/formats.md): 0 success, 2 bad usage or bad input (one line on stderr naming the
file, key or line), 1 any other failure. Tracebacks are shown only with ``UWBNAV_DEBUG=1``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from uwbnav import __version__
from uwbnav.errors import UwbnavError

# Sub-command modules under uwbnav.cli, in the order `uwbnav --help` lists them.
COMMANDS = ("demo", "run", "check", "locate", "calibrate", "plan", "replay", "simulate", "bench", "view")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (every sub-command registered)."""
    parser = argparse.ArgumentParser(
        prog="uwbnav", description="UWB voice navigation for blind and low-vision walkers."
    )
    parser.add_argument("--version", action="version", version=f"uwbnav {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"uwbnav.cli.{name}").add_parser(sub)
    return parser


def _setup_logging(verbose: int) -> None:
    level = logging.WARNING if verbose == 0 else logging.INFO if verbose == 1 else logging.DEBUG
    # journald adds its own timestamps; keep lines short and greppable.
    logging.basicConfig(level=level, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _setup_logging(args.verbose)
    debug = os.environ.get("UWBNAV_DEBUG") == "1"
    try:
        rc = args.func(args)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # `uwbnav locate ... | head` closes the pipe early; that is not an error.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (UwbnavError, ValueError, OSError) as e:
        if debug:
            raise
        print(f"uwbnav {args.command}: error: {e}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    except Exception as e:  # a bug: still one line for the admin, the traceback on request
        if debug:
            raise
        print(
            f"uwbnav {args.command}: internal error: {type(e).__name__}: {e} "
            "(run with UWBNAV_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1
    return int(rc or 0)


if __name__ == "__main__":
    raise SystemExit(main())
