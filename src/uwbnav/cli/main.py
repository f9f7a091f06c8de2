"""Entry point of the ``uwbnav`` command.

Exit codes (docs/formats.md): 0 success, 2 bad usage or bad input (one line on stderr naming the
file, key or line), 1 any other failure. Tracebacks are shown only with ``UWBNAV_DEBUG=1``.

Sub-commands are registered by name: only the module of the command being run is imported, so
``uwbnav --help`` (and a typo) costs neither numpy, scipy (through filterpy), matplotlib nor
aiohttp. ``uwbnav bench startup`` measures it.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Iterable, Sequence
from typing import Any

from uwbnav import __version__
from uwbnav.errors import UwbnavError

#: Sub-commands, in the order ``uwbnav --help`` lists them, with the line it shows for each. Each
#: lives in ``uwbnav.cli.<name>``, whose ``add_parser(sub)`` registers its options.
COMMANDS: dict[str, str] = {
    "demo": "one simulated trip in the bundled room, printing each spoken instruction",
    "run": "run the navigation daemon",
    "check": "probe each configured device and report what it finds",
    "locate": "position fixes from a range log (JSON Lines on stdout)",
    "calibrate": "per-anchor range offsets from recordings at known points",
    "plan": "plan a route on a map (D* Lite, with clearance)",
    "replay": "run a session log through the pipeline",
    "simulate": "run N seeded simulated trips (or --table2) and summarise them",
    "bench": "run benchmarks and print figures",
    "view": "watch a recorded session in the status page (play/pause/seek/speed)",
}


class _Commands:
    """What a command module's ``add_parser(sub)`` is given: the sub-parsers, with its summary filled in."""

    def __init__(self, sub: Any) -> None:
        self._sub = sub

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        kwargs.setdefault("help", COMMANDS[name])
        kwargs.setdefault("description", COMMANDS[name][:1].upper() + COMMANDS[name][1:] + ".")
        return self._sub.add_parser(name, **kwargs)


def build_parser(load: Iterable[str] = tuple(COMMANDS)) -> argparse.ArgumentParser:
    """The argument parser; the commands in ``load`` get their options (their modules are imported).

    The others are listed by name and summary only, which is all ``uwbnav --help`` shows.
    """
    parser = argparse.ArgumentParser(
        prog="uwbnav", description="UWB voice navigation for blind and low-vision walkers."
    )
    parser.add_argument("--version", action="version", version=f"uwbnav {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    load = set(load)
    for name, summary in COMMANDS.items():
        if name in load:
            importlib.import_module(f"uwbnav.cli.{name}").add_parser(_Commands(sub))
        else:
            sub.add_parser(name, help=summary, add_help=False)
    return parser


def command_in(argv: Sequence[str]) -> str | None:
    """The sub-command ``argv`` runs: its first word that is not an option (the top-level options take no value)."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def _setup_logging(verbose: int) -> None:
    level = logging.WARNING if verbose == 0 else logging.INFO if verbose == 1 else logging.DEBUG
    # journald adds its own timestamps; keep lines short and greppable.
    logging.basicConfig(level=level, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    words = sys.argv[1:] if argv is None else argv
    command = command_in(words)
    parser = build_parser(() if command is None else (command,))
    args = parser.parse_args(words)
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
