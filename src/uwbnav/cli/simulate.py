"""``uwbnav simulate``: a batch of simulated trips, or the paper's Table II (``--table2``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from uwbnav.cli import checks
from uwbnav.cli.maps import MAP_HELP, resolve_map
from uwbnav.daemon.config import SCHEMA
from uwbnav.errors import ConfigError

#: Trials in one batch: each is a whole simulated trip (~0.2 s of CPU) and keeps its result,
#: so 100 000 is hours of work and a few hundred MB; more is a typo.
MAX_TRIALS = 100_000
#: Worker processes: more than the machine's cores only costs memory.
MAX_WORKERS = 64
#: PNGs drawn besides failures (0: failures only).
MAX_PLOT_COUNT = 1000


def _person_choices() -> tuple[str, ...]:
    """The presets ``[sim] person`` accepts (the config schema's list, which the presets' own test
    holds equal to ``uwbnav.sim.person.PERSON_NAMES``; importing the simulator here would load it
    at every command's start)."""
    return tuple(next(k for k in SCHEMA["sim"] if k.name == "person").choices or ())


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "simulate",
        description="Simulated trips with the real daemon code: random start/destination pairs in a "
        "bundled map. Scenario 'static': the room is the map; 'rearranged': the furniture has moved "
        "(half the trials get the new map before the trip, half while walking).",
    )
    p.add_argument(
        "--scenario",
        choices=("static", "rearranged"),
        default="static",
        help="static: the room is the map; rearranged: the furniture has moved (default static)",
    )
    p.add_argument("--trials", type=int, default=20, help="number of trips (default 20)")
    p.add_argument("--seed", type=int, default=0, help="batch seed (default 0)")
    p.add_argument("--map", default="lab", metavar="MAP", help=f"{MAP_HELP} (default lab)")
    p.add_argument(
        "--config", metavar="PATH", help="daemon config whose tunables to use (default examples/sim.toml)"
    )
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPUs, at most 2)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--plot", metavar="DIR", help="write PNGs of the first few trials (and every failure) to DIR"
    )
    p.add_argument(
        "--plot-count", type=int, default=4, metavar="N", help="how many trials --plot draws besides failures"
    )
    p.add_argument(
        "--table2", action="store_true", help="print the Table II reproduction (eq. 7 at P1..P5) and exit"
    )
    p.add_argument(
        "--person",
        default="default",
        metavar="NAME",
        help=f"who walks: a person preset ({', '.join(_person_choices())}; docs/simulation.md 'People')",
    )
    p.add_argument(
        "--baseline",
        metavar="OLD.json",
        help="compare trip by trip with an earlier --json summary of the same batch (trips that now "
        "succeed or fail, and whether that split is more than chance; time, Stop.s and prompts "
        "on the trips both arrive in)",
    )
    p.add_argument(
        "--ideal-fixes",
        type=float,
        nargs="?",
        const=0.0,
        default=None,
        metavar="LAG_S",
        help="measure what positioning costs: the guide is told the walker's true position (LAG_S "
        "seconds late, default 0) instead of the positioner's fixes (docs/simulation.md)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the batch (or Table II) and print the summary."""
    checks.seed("--seed", args.seed)
    map_path = str(resolve_map(args.map))
    if args.config and not Path(args.config).is_file():
        raise ConfigError(f"{args.config}: no such config file")
    if args.table2:
        if args.baseline:
            raise ConfigError("--baseline compares two batches of trips; --table2 runs none")
        return _table2(args, map_path)
    checks.in_range("--trials", args.trials, 1, MAX_TRIALS)
    if args.workers is not None:
        checks.in_range("--workers", args.workers, 1, MAX_WORKERS)
    if args.ideal_fixes is not None:
        from uwbnav.sim.ideal_fixes import MAX_LAG_S

        checks.in_range("--ideal-fixes", args.ideal_fixes, 0.0, MAX_LAG_S, "s")
    checks.in_range("--plot-count", args.plot_count, 0, MAX_PLOT_COUNT)
    if args.plot:
        checks.output_dir("--plot", args.plot)
    from uwbnav.sim.batch import ProgressBar, run_batch
    from uwbnav.sim.person import person

    person(args.person)  # an unknown name is a usage error before anything runs
    from uwbnav.sim import paired

    # a bad baseline file is a usage error before the batch runs
    baseline = paired.load_baseline(args.baseline) if args.baseline else None

    bar = ProgressBar(args.trials, sys.stderr)
    if args.no_progress or args.trials < 5:
        bar.enabled = False
    summary = run_batch(
        args.scenario,
        args.trials,
        args.seed,
        map_path,
        config_path=args.config,
        workers=args.workers,
        progress=lambda r: bar.update(r.success),
        person=args.person,
        ideal_fixes_lag_s=args.ideal_fixes,
    )
    d = summary.to_dict()
    from uwbnav.sim.fix_quality import BATCH_FIGURES, fix_quality

    # With several workers the trials hand back every 2nd fix (sim/batch.py): the same figures
    # to a few per mille; --workers 1 scores every fix.
    q = fix_quality(summary.results)
    d["positioning"] = {k: q[k] for k in BATCH_FIGURES}
    if args.plot:
        d["plots"] = _plots(args, summary)
    if baseline is not None:
        d["paired"] = paired.compare(baseline, d, where=args.baseline)
    if args.json:
        print(json.dumps(d))
        return 0
    print(f"scenario {d['scenario']}, seed {d['seed']}, map {map_path}")
    print(f"  trials        {d['trials']}")
    print(f"  successes     {d['successes']} ({100 * d['success_rate']:.1f} %)")
    print(f"  collisions    {d['collisions']}")
    print(f"  mean time     {d['mean_time_s']:.1f} s")
    print(f"  path ratio    {d['path_ratio']:.3f} (walked / optimal, successful trips)")
    print(f"  person        {d['person']}")
    if d["fixes"] == "ideal":
        print(f"  fixes         ideal (the true position, {d['ideal_fixes_lag_s']:g} s late)")
    print(f"  prompts / m   {d['prompts_per_m']:.2f} (median, successful trips)")
    print(f"  stops / trip  {d['stops_per_trip']:.2f}   time / own walk {d['time_ratio']:.2f} (median)")
    if d["scenario"] == "rearranged":
        print(
            f"  map before    {_pct(d['success_rate_before'])}   map during  {_pct(d['success_rate_during'])}"
        )
    print(f"  outcomes      {', '.join(f'{k} {v}' for k, v in sorted(d['outcomes'].items()))}")
    pq = d["positioning"]
    print(
        f"  positioning   coverage {100 * pq['coverage']:.2f} %, error of valid fixes p90 "
        f"{pq['error_p90_m']:.3f} m, max {pq['error_max_m']:.2f} m, {pq['over_0_6_m']} over 0.6 m, "
        f"{pq['in_wall']} in walls or off the map"
    )
    print(
        f"  fix 1σ        median {pq['sigma_p50_m']:.3f} m; {100 * pq['within_sigma']:.0f} % of valid fixes "
        f"within it, {100 * pq['within_2sigma']:.0f} % within 2σ; RMS error / RMS 1σ "
        f"{pq['error_over_sigma']:.2f} (honest: ~63 %, ~98 %, 1.0)"
    )
    if d["failed_seeds"]:
        print(f"  failed seeds  {' '.join(str(s) for s in d['failed_seeds'][:20])}")
    if "paired" in d:
        for line in paired.describe(d["paired"]):
            print(f"  {line}")
    print(f"  wall time     {d['wall_s']:.1f} s")
    for p in d.get("plots", []):
        print(f"  plot          {p}")
    return 0


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _plots(args: argparse.Namespace, summary) -> list[str]:
    """Re-run the chosen trials in-process (deterministic) for full tracks and draw them."""
    from uwbnav.sim.batch import trial_specs
    from uwbnav.sim.plot import plot_trial
    from uwbnav.sim.trial import run_trial

    specs = trial_specs(args.scenario, args.trials, args.seed, str(resolve_map(args.map)), args.config)
    chosen = set(range(min(args.plot_count, len(specs))))
    chosen |= {i for i, r in enumerate(summary.results) if not r.success}
    out = []
    for i in sorted(chosen)[: max(args.plot_count, 0) + 20]:
        r = run_trial(specs[i])
        path = Path(args.plot) / f"trial-{args.scenario}-{r.seed}-{r.outcome}.png"
        out.append(str(plot_trial(r, path)))
    return out


def _table2(args: argparse.Namespace, map_path: str) -> int:
    from uwbnav.planning import load_map
    from uwbnav.sim.table2 import average, format_table2, reproduce_table2
    from uwbnav.sim.trial import room_occupancy

    navmap = load_map(map_path)
    anchors = list(navmap.anchors)
    rows = reproduce_table2(anchors, room_occupancy(navmap, map_path), seed=args.seed)
    if args.json:
        m, x, r = average(rows)
        print(
            json.dumps(
                {
                    "rows": [
                        {
                            "point": row.name,
                            "x": row.x_m,
                            "y": row.y_m,
                            "mean_cm": round(row.mean_cm, 2),
                            "max_cm": round(row.max_cm, 2),
                            "rmse_cm": round(row.rmse_cm, 2),
                        }
                        for row in rows
                    ],
                    "average": {"mean_cm": round(m, 2), "max_cm": round(x, 2), "rmse_cm": round(r, 2)},
                }
            )
        )
        return 0
    print(format_table2(rows))
    return 0
