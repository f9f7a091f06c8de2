"""Two batches of the same trips, compared trip by trip (``uwbnav simulate --baseline OLD.json``).

A batch seed fixes every trip's start, destination and person, so two runs of the same batch
with different code differ only where the change changed a trip. Their success rates move by
chance too: a changed fix or prompt sends a trip down another path, and on 100 trips of 60 %
success the rate's own spread is ±5 points. Counting the trips that now succeed and those that
now fail, and asking how likely so lopsided a split is if the change made no difference (the
exact two-sided McNemar test), tells a gain from a reshuffle.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path
from typing import Any

from uwbnav.errors import ConfigError
from uwbnav.sim.batch import SEED_STRIDE

#: below this the split of changed trips is called a real difference, not chance
SIGNIFICANT_P = 0.05

#: the batch keys that must agree for the trips to be the same trips
_SAME = ("scenario", "seed", "person", "map")


def load_baseline(path: str | Path) -> dict[str, Any]:
    """A ``uwbnav simulate --json`` summary from ``path``; :class:`ConfigError` if it is not one."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such baseline file (the output of uwbnav simulate --json)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"{p}: not a uwbnav simulate --json summary ({e})") from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{p}: not a uwbnav simulate --json summary (not a JSON object)")
    missing = [k for k in (*_SAME, "trials", "failed_seeds") if k not in doc]
    if missing:
        raise ConfigError(f"{p}: not a uwbnav simulate --json summary (missing {', '.join(missing)})")
    for key in ("failed_seeds", "collision_seeds"):
        seeds = doc.get(key, [])
        if not isinstance(seeds, list) or not all(isinstance(x, int) for x in seeds):
            raise ConfigError(f"{p}: {key} must be a list of trial seeds (whole numbers)")
    arrived = doc.get("arrived_trips", {})
    if not isinstance(arrived, dict) or not all(
        isinstance(k, str) and k.isdigit() and isinstance(v, dict) for k, v in arrived.items()
    ):
        raise ConfigError(f"{p}: arrived_trips must map trial seeds to each trip's figures")
    if not isinstance(doc["trials"], int) or doc["trials"] < 1:
        raise ConfigError(f"{p}: trials must be a whole number of at least 1, got {doc['trials']!r}")
    return doc


def exact_mcnemar_p(gained: int, lost: int) -> float:
    """Two-sided exact p of ``gained`` against ``lost`` changed trips if either way is as likely."""
    n = gained + lost
    if n == 0:
        return 1.0
    k = min(gained, lost)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def compare(baseline: dict[str, Any], current: dict[str, Any], *, where: str = "baseline") -> dict[str, Any]:
    """Trip-by-trip comparison of two summaries of the same batch (:func:`load_baseline`'s form).

    Only the trips both ran count (the shorter batch's). :class:`ConfigError` when the batches are
    not the same trips (another scenario, batch seed, person or map).
    """
    for k in _SAME:
        if baseline.get(k) != current.get(k):
            raise ConfigError(
                f"{where}: not the same trips ({k} {baseline.get(k)!r} there, {current.get(k)!r} here); "
                "run the baseline with the same --scenario, --seed, --person and --map"
            )
    n = min(int(baseline["trials"]), int(current["trials"]))
    first = int(current["seed"]) * SEED_STRIDE
    common = set(range(first, first + n))
    old_fail = set(baseline["failed_seeds"]) & common
    new_fail = set(current["failed_seeds"]) & common
    gained, lost = sorted(old_fail - new_fail), sorted(new_fail - old_fail)
    p = exact_mcnemar_p(len(gained), len(lost))
    out: dict[str, Any] = {
        "baseline": where,
        "trials": n,
        "baseline_success_rate": round((n - len(old_fail)) / n, 4),
        "success_rate": round((n - len(new_fail)) / n, 4),
        "now_succeed": gained,
        "now_fail": lost,
        "p_value": round(p, 4),
        "significant": p < SIGNIFICANT_P,
    }
    if "collision_seeds" in baseline and "collision_seeds" in current:
        old_c = set(baseline["collision_seeds"]) & common
        new_c = set(current["collision_seeds"]) & common
        out["collisions"] = {
            "baseline": len(old_c),
            "now": len(new_c),
            "new": sorted(new_c - old_c),
            "gone": sorted(old_c - new_c),
            "p_value": round(exact_mcnemar_p(len(old_c - new_c), len(new_c - old_c)), 4),
        }
    both = _both_arrived(baseline, current, common)
    if both is not None:
        out["both_arrived"] = both
    return out


#: the per-trip figures compared on trips that arrive in both batches
_TRIP_FIGURES = ("time_ratio", "stops", "prompts_per_m")


def _both_arrived(
    baseline: dict[str, Any], current: dict[str, Any], common: set[int]
) -> dict[str, Any] | None:
    """Time, "Stop."s and prompts on the trips both batches arrive in (their own medians are over
    different trips: a change that saves hard trips adds long ones to the successes)."""
    old, new = baseline.get("arrived_trips"), current.get("arrived_trips")
    if not isinstance(old, dict) or not isinstance(new, dict):
        return None  # a summary from before per-trip figures were kept
    seeds = sorted(int(k) for k in set(old) & set(new) if int(k) in common)
    out: dict[str, Any] = {"trips": len(seeds)}
    for key in _TRIP_FIGURES:
        pairs = [
            (float(a), float(b))
            for a, b in ((old[str(s)].get(key), new[str(s)].get(key)) for s in seeds)
            if isinstance(a, (int, float)) and isinstance(b, (int, float))
        ]
        lower = sum(b < a for a, b in pairs)
        higher = sum(b > a for a, b in pairs)
        out[key] = {
            "baseline_median": _median([a for a, _ in pairs]),
            "median": _median([b for _, b in pairs]),
            "baseline_mean": _mean([a for a, _ in pairs]),
            "mean": _mean([b for _, b in pairs]),
            "lower": lower,
            "higher": higher,
            # the sign test: as many trips lower as higher if the change made no difference
            "p_value": round(exact_mcnemar_p(lower, higher), 4),
        }
    return out


def _median(xs: list[float]) -> float | None:
    return round(statistics.median(xs), 3) if xs else None


def _mean(xs: list[float]) -> float | None:
    return round(statistics.fmean(xs), 3) if xs else None


def describe(paired: dict[str, Any]) -> list[str]:
    """The comparison as lines of text for the terminal."""
    n = paired["trials"]
    verdict = "a real difference" if paired["significant"] else "within chance"
    lines = [
        f"against {paired['baseline']} ({n} common trips): success "
        f"{100 * paired['baseline_success_rate']:.1f} % -> {100 * paired['success_rate']:.1f} %; "
        f"{len(paired['now_succeed'])} trips now succeed, {len(paired['now_fail'])} now fail "
        f"(exact two-sided p {paired['p_value']:.2f}: {verdict})"
    ]
    c = paired.get("collisions")
    if c is not None:
        lines.append(
            f"collisions {c['baseline']} -> {c['now']} ({len(c['new'])} new, {len(c['gone'])} gone, "
            f"p {c['p_value']:.2f})"
        )
    b = paired.get("both_arrived")
    if b is not None and b["trips"]:
        tr, st, pm = b["time_ratio"], b["stops"], b["prompts_per_m"]
        lines.append(
            f"on the {b['trips']} trips both arrive in: time ratio (median) {_num(tr['baseline_median'])} -> "
            f"{_num(tr['median'])} ({tr['lower']} faster, {tr['higher']} slower, p {tr['p_value']:.2f}); "
            f'"Stop."s per trip {_num(st["baseline_mean"])} -> {_num(st["mean"])} (p {st["p_value"]:.2f}); '
            f"prompts per metre (median) {_num(pm['baseline_median'])} -> {_num(pm['median'])} "
            f"(p {pm['p_value']:.2f})"
        )
    return lines


def _num(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}"
