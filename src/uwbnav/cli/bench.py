"""``uwbnav bench [planning|positioning|sim|web]``: run benchmarks and print one table."""

from __future__ import annotations

import argparse
import importlib
import json
from typing import Any

from uwbnav.bench import AREAS


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("bench")
    p.add_argument(
        "areas",
        nargs="*",
        metavar="AREA",
        help=f"one or more of {', '.join(AREAS)} (default: planning positioning sim)",
    )
    p.add_argument("--quick", action="store_true", help="smaller workloads, for a smoke run")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=run)


def _flatten(prefix: str, value: Any, out: list[tuple[str, Any]]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    else:
        out.append((prefix, value))


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def run(args: argparse.Namespace) -> int:
    """Run the selected benchmark areas."""
    for a in args.areas:
        if a not in AREAS:
            raise ValueError(f"unknown benchmark area {a!r}; choose from {', '.join(AREAS)}")
    areas = args.areas or ["planning", "positioning", "sim"]
    results: dict[str, Any] = {}
    for area in areas:
        mod = importlib.import_module(f"uwbnav.bench.{area}")
        results[area] = mod.run(quick=args.quick)
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    rows: list[tuple[str, Any]] = []
    _flatten("", results, rows)
    width = max((len(k) for k, _ in rows), default=10)
    for k, v in rows:
        print(f"{k:<{width}}  {_fmt(v)}")
    return 0
