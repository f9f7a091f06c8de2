"""``uwbnav`` itself: sub-commands registered by name, cheap ``--help``, help text on every option."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from uwbnav.cli.main import COMMANDS, build_parser, command_in, main

#: What ``uwbnav --help`` must not import (seconds on a Pi 4 between them).
HEAVY = ("numpy", "scipy", "filterpy", "matplotlib", "aiohttp", "yaml", "uwbnav.daemon", "uwbnav.sim")


def _imported_by(argv: list[str]) -> list[str]:
    code = (
        "import sys, json\n"
        "from uwbnav.cli.main import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        "print(json.dumps(sorted(sys.modules)), file=sys.stderr)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    return json.loads(r.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], [], ["nosuchcommand"], ["--version"]])
def test_top_level_help_imports_no_heavy_module(argv):
    mods = _imported_by(argv)
    heavy = [m for m in mods if m.split(".")[0] in HEAVY or m.startswith(HEAVY)]
    assert heavy == []


def test_a_command_imports_its_own_module_only():
    mods = _imported_by(["plan", "--help"])
    cli = {m for m in mods if m.startswith("uwbnav.cli.")}
    assert "uwbnav.cli.plan" in cli
    assert not cli & {f"uwbnav.cli.{c}" for c in COMMANDS if c != "plan"}


def test_help_lists_every_command_with_its_summary(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for name, summary in COMMANDS.items():
        assert f"{name} {summary}" in out


def test_every_command_and_option_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == list(COMMANDS)
    missing = []
    for name, p in sub.choices.items():
        assert p.description, name
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            if not a.help or a.help == argparse.SUPPRESS:
                missing.append(f"{name} {'/'.join(a.option_strings) or a.dest}")
    assert missing == []


def test_command_in_skips_top_level_options():
    assert command_in(["-v", "run", "--config", "x"]) == "run"
    assert command_in(["-vv", "--verbose", "plan", "lab"]) == "plan"
    assert command_in(["--help"]) is None
    assert command_in(["nope", "run"]) is None
    assert command_in(["--", "run"]) is None


def test_subcommand_help_works_for_every_command(capsys):
    for name in COMMANDS:
        with pytest.raises(SystemExit) as e:
            main([name, "--help"])
        assert e.value.code == 0
        assert f"usage: uwbnav {name}" in capsys.readouterr().out
