"""N seeded, independent trips and their summary (``uwbnav simulate``, ``uwbnav bench sim``).

Trial ``i`` of a batch with seed ``S`` runs with the seed ``S * 1_000_003 + i``, so a batch is
reproducible, any single trial can be re-run alone (``--only``/``run_trial``), and growing a
batch keeps the trials it already had. In the ``rearranged`` scenario even trials learn of the
moved furniture before the trip (the daemon starts on the updated map), odd trials during it
(the map file changes on disk mid-trip and the daemon's map watcher picks it up).

Trials run in worker processes (``workers``, default: the CPU count, at most 2 on the Pi-class
machines this targets); results come back in trial order whatever the scheduling, so the summary
does not depend on the number of workers.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, TextIO

from uwbnav.sim.trial import TrialResult, TrialSpec, run_trial

SCENARIOS = ("static", "rearranged")
SEED_STRIDE = 1_000_003


def trial_specs(
    scenario: str,
    trials: int,
    seed: int,
    map_path: str,
    config_path: str | None = None,
    person: str = "default",
    ideal_fixes_lag_s: float | None = None,
) -> list[TrialSpec]:
    """The specs of a batch, in order (``ideal_fixes_lag_s``: see :mod:`uwbnav.sim.ideal_fixes`)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose from {', '.join(SCENARIOS)}")
    if trials < 1:
        raise ValueError(f"--trials must be at least 1, got {trials}")
    specs = []
    for i in range(trials):
        update = "none" if scenario == "static" else ("before" if i % 2 == 0 else "during")
        specs.append(
            TrialSpec(
                seed * SEED_STRIDE + i,
                map_path,
                scenario,
                update,
                config_path,
                person=person,
                ideal_fixes_lag_s=ideal_fixes_lag_s,
            )
        )
    return specs


@dataclass
class BatchSummary:
    """The figures of a batch (``--json`` prints :meth:`to_dict`)."""

    scenario: str
    seed: int
    results: list[TrialResult]
    wall_s: float = 0.0
    person: str = "default"
    map_name: str = ""
    ideal_fixes_lag_s: float | None = None  # None: the product's fixes (sim/ideal_fixes.py)

    @property
    def trials(self) -> int:
        """Number of trips run."""
        return len(self.results)

    @property
    def successes(self) -> int:
        """Trips that arrived in the arrival radius without collision before the timeout."""
        return sum(r.success for r in self.results)

    def to_dict(self) -> dict[str, Any]:
        """The documented ``uwbnav simulate --json`` summary keys plus breakdowns."""
        res = self.results
        ok = [r for r in res if r.success]
        ratios = [r.path_ratio for r in ok if math.isfinite(r.path_ratio)]
        outcomes: dict[str, int] = {}
        for r in res:
            outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
        d: dict[str, Any] = {
            "scenario": self.scenario,
            "seed": self.seed,
            "trials": len(res),
            "successes": len(ok),
            "success_rate": round(len(ok) / len(res), 4) if res else 0.0,
            "collisions": sum(r.collision for r in res),
            "mean_time_s": round(_mean([r.time_s for r in ok]), 2),
            "path_ratio": round(_mean(ratios), 4),
            "max_path_ratio": round(max(ratios), 3) if ratios else math.nan,
            "mean_walked_m": round(_mean([r.walked_m for r in ok]), 3),
            "mean_optimal_m": round(_mean([r.optimal_m for r in ok]), 3),
            "mean_arrival_error_m": round(
                _mean([r.arrival_error_m for r in ok if r.arrival_error_m is not None]), 3
            ),
            "mean_says_per_trip": round(_mean([len(r.says) for r in res]), 2),
            # issue-12 figures, over successful trips: how chatty and how slow guidance is
            "person": self.person,
            "map": self.map_name,
            # what the guide was told of where the person is: the product's fixes, or ideal ones
            "fixes": "positioner" if self.ideal_fixes_lag_s is None else "ideal",
            "ideal_fixes_lag_s": self.ideal_fixes_lag_s,
            "prompts_per_m": round(
                _median([r.prompts_per_m for r in ok if math.isfinite(r.prompts_per_m)]), 3
            ),
            "stops_per_trip": round(_mean([float(r.stops) for r in ok]), 2),
            "time_ratio": round(_median([r.time_ratio for r in ok if math.isfinite(r.time_ratio)]), 3),
            "heard_share": round(sum(r.heard for r in res) / max(1, sum(len(r.says) for r in res)), 3),
            "outcomes": outcomes,
            "failed_seeds": [r.seed for r in res if not r.success],
            "collision_seeds": [r.seed for r in res if r.collision],
            # per successful trip, so that two batches of the same trips can be compared on the
            # trips both arrive in (``--baseline``): the medians above are over different trips
            "arrived_trips": {str(r.seed): _trip_figures(r) for r in ok},
            # trips whose installation ran uncalibrated: the product refused the survey
            "uncalibrated_trips": sum(not r.calibrated for r in res),
            "wall_s": round(self.wall_s, 2),
        }
        if self.scenario == "rearranged":
            for mode in ("before", "during"):
                sub = [r for r in res if r.map_update == mode]
                d[f"success_rate_{mode}"] = round(sum(r.success for r in sub) / len(sub), 4) if sub else None
        return d


def _trip_figures(r: TrialResult) -> dict[str, float | int | None]:
    """A successful trip's calm and speed: time ratio, "Stop."s and prompts per metre."""
    return {
        "time_ratio": round(r.time_ratio, 3) if math.isfinite(r.time_ratio) else None,
        "stops": r.stops,
        "prompts_per_m": round(r.prompts_per_m, 3) if math.isfinite(r.prompts_per_m) else None,
    }


def _mean(xs: Sequence[float]) -> float:
    return float(sum(xs) / len(xs)) if xs else math.nan


def _median(xs: Sequence[float]) -> float:
    if not xs:
        return math.nan
    v = sorted(xs)
    n = len(v)
    return float(v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2.0)


def default_workers() -> int:
    """Worker processes: one per CPU, at most 2 (the target is a Raspberry Pi 4 class machine)."""
    return max(1, min(2, os.cpu_count() or 1))


class ProgressBar:
    """A one-line text progress bar on a terminal (silent when ``stream`` is not a TTY)."""

    def __init__(
        self, total: int, stream: TextIO | None = None, *, label: str = "trials", force: bool = False
    ):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.label = label
        self.enabled = force or bool(getattr(self.stream, "isatty", lambda: False)())
        self.done = 0
        self.ok = 0

    def update(self, success: bool) -> None:
        """One more trial finished."""
        self.done += 1
        self.ok += int(success)
        if not self.enabled:
            return
        width = 30
        fill = int(width * self.done / max(1, self.total))
        bar = "#" * fill + "-" * (width - fill)
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} {self.label}, {self.ok} ok")
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_batch(
    scenario: str = "static",
    trials: int = 20,
    seed: int = 0,
    map_path: str | None = None,
    *,
    config_path: str | None = None,
    workers: int | None = None,
    progress: Callable[[TrialResult], None] | None = None,
    person: str = "default",
    ideal_fixes_lag_s: float | None = None,
) -> BatchSummary:
    """Run a batch of trips; ``progress`` is called once per finished trial (in trial order).

    ``ideal_fixes_lag_s``: None for the product's fixes, else ideal ones that many seconds late
    (:mod:`uwbnav.sim.ideal_fixes`).
    """
    import time

    from uwbnav.sim.trial import bundled_map

    mp = str(map_path) if map_path else str(bundled_map("lab"))
    specs = trial_specs(scenario, trials, seed, mp, config_path, person, ideal_fixes_lag_s)
    n = workers if workers is not None else default_workers()
    t0 = time.monotonic()
    results: list[TrialResult] = []
    if n <= 1 or len(specs) == 1:
        for s in specs:
            r = run_trial(s)
            results.append(r)
            if progress:
                progress(r)
    else:
        with ProcessPoolExecutor(max_workers=n) as ex:
            for r in ex.map(_run_light, specs, chunksize=1):
                results.append(r)
                if progress:
                    progress(r)
    from pathlib import Path

    return BatchSummary(
        scenario, seed, results, time.monotonic() - t0, person, Path(mp).stem, ideal_fixes_lag_s
    )


def _run_light(spec: TrialSpec) -> TrialResult:
    """A trial in a worker, with the bulky tracks thinned so results pickle back quickly."""
    r = run_trial(spec)
    r.track = r.track[::5]
    r.fixes = r.fixes[::2]
    return r
