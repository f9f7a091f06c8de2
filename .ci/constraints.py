"""constraints.txt: the pinned runtime closure of uwbnav, written from and checked against this venv.

    .venv/bin/python .ci/constraints.py --write    # after changing a dependency in pyproject.toml
    .venv/bin/python .ci/constraints.py --check    # what tests/test_packaging.py runs

The closure is every distribution ``[project] dependencies`` pulls in, transitively, with
environment markers evaluated here (no extras: the appliance installs no `test` or `dev`).
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import re
import sys
import tomllib
from pathlib import Path

from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.version import Version

REPO = Path(__file__).resolve().parents[1]
CONSTRAINTS = REPO / "constraints.txt"
HEADER = """\
# Pinned versions of uwbnav's runtime dependencies and everything they pull in (Python 3.11,
# Linux): the versions the tests run on. `.ci/setup` installs with `-c constraints.txt`, and so
# does the appliance install (systemd/install.sh, docs/pi-setup.md). After changing a dependency
# in pyproject.toml, regenerate it from a venv made by .ci/setup:
#     .venv/bin/python .ci/constraints.py --write
# tests/test_packaging.py fails when a dependency is missing here, a pin is not allowed by
# pyproject.toml, a pin is stale, or the venv runs other versions.
"""


def canonical(name: str) -> str:
    """PEP 503 normalised name."""
    return re.sub(r"[-_.]+", "-", name).lower()


def direct_requirements() -> list[Requirement]:
    """``[project] dependencies`` of pyproject.toml."""
    doc = tomllib.loads((REPO / "pyproject.toml").read_text())
    return [Requirement(r) for r in doc["project"]["dependencies"]]


def _applies(req: Requirement) -> bool:
    env = default_environment()
    env["extra"] = ""
    return req.marker is None or req.marker.evaluate(env)


def closure() -> dict[str, tuple[str, str]]:
    """canonical name → (name, installed version) of the runtime closure. :raises PackageNotFoundError:"""
    out: dict[str, tuple[str, str]] = {}
    todo = [r for r in direct_requirements() if _applies(r)]
    while todo:
        req = todo.pop()
        key = canonical(req.name)
        if key in out:
            continue
        dist = md.distribution(req.name)
        out[key] = (dist.metadata["Name"], dist.version)
        todo += [r for r in map(Requirement, dist.requires or []) if _applies(r)]
    return dict(sorted(out.items()))


def read_pins(path: Path | None = None) -> dict[str, tuple[str, str]]:
    """canonical name → (name, version) of each ``name==version`` line."""
    path = path or CONSTRAINTS
    pins = {}
    for lineno, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)", line)
        if m is None:
            raise ValueError(f"{path}:{lineno}: expected name==version, got {raw!r}")
        pins[canonical(m.group(1))] = (m.group(1), m.group(2))
    return pins


def problems(path: Path | None = None) -> list[str]:
    """Everything wrong with constraints.txt (or ``path``) against pyproject.toml and this venv."""
    out = []
    pins = read_pins(path)
    for req in direct_requirements():
        pin = pins.get(canonical(req.name))
        if pin is None:
            out.append(f"{req.name}: a runtime dependency with no pin")
        elif not req.specifier.contains(Version(pin[1]), prereleases=True):
            out.append(f"{req.name}=={pin[1]}: not allowed by pyproject.toml ({req})")
    try:
        have = closure()
    except md.PackageNotFoundError as e:
        return [*out, f"{e.name}: a runtime dependency not installed here (run .ci/setup)"]
    for key, (name, version) in have.items():
        if key not in pins:
            out.append(f"{name}: pulled in at runtime but not pinned")
        elif pins[key][1] != version:
            out.append(f"{name}: pinned {pins[key][1]}, installed {version} (run .ci/setup, or --write)")
    out += [
        f"{name}: pinned but not a runtime dependency any more"
        for k, (name, _v) in pins.items()
        if k not in have
    ]
    return out


def write() -> None:
    """Rewrite constraints.txt from this venv."""
    lines = [f"{name}=={version}" for name, version in closure().values()]
    CONSTRAINTS.write_text(HEADER + "\n".join(lines) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true", help="rewrite constraints.txt from this venv")
    g.add_argument("--check", action="store_true", help="exit 1 listing what is wrong with it")
    args = ap.parse_args()
    if args.write:
        write()
        print(f"wrote {CONSTRAINTS}")
        return 0
    found = problems()
    for p in found:
        print(f"constraints.txt: {p}", file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
