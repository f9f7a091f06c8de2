"""``uwbnav bench sim``: a short simulated batch per scenario, and the Table II reproduction.

Figures per bundled map (lab, clinic, office), scenario and person preset: success rate, collisions, timeouts,
path ratio, prompts per metre walked, "Stop."s per trip, trip time over the person's own
walking time of the optimal path, mean trip time; wall time per
trial (the target: a 200-trial batch in under 5 minutes on a 2-core machine); per map, the
positioning over all its trips (``<map>/positioning``: valid-fix coverage, error distribution
of valid fixes, fixes over 0.6 m, valid fixes in walls); and the Table II averages beside the
paper's.
"""

from __future__ import annotations

from typing import Any


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark; ``quick`` shrinks the batches for a smoke run."""
    from uwbnav.planning import load_map
    from uwbnav.planning.mapfile import bundled_map_names
    from uwbnav.sim.batch import default_workers, run_batch
    from uwbnav.sim.fix_quality import BATCH_FIGURES, fix_quality
    from uwbnav.sim.person import PERSON_NAMES
    from uwbnav.sim.table2 import PAPER_AVERAGE_CM, average, reproduce_table2
    from uwbnav.sim.trial import bundled_map, room_occupancy

    map_path = str(bundled_map("lab"))
    trials = 4 if quick else 20
    out: dict[str, Any] = {"trials_per_scenario": trials, "workers": default_workers()}
    # every bundled map and every person preset, speech taking its time (the figures of issue 12)
    cells = [(m, sc) for m in bundled_map_names() for sc in ("static", "rearranged")]
    trips_of_map: dict[str, list[Any]] = {}
    for m, scenario in cells:
        for who in PERSON_NAMES:
            s = run_batch(scenario, trials, seed=0, map_path=str(bundled_map(m)), person=who)
            trips_of_map.setdefault(m, []).extend(s.results)
            d = s.to_dict()
            out[f"{m}/{scenario}/{who}"] = {
                "success_rate": d["success_rate"],
                "collisions": d["collisions"],
                "timeouts": d["outcomes"].get("timeout", 0),
                "path_ratio": d["path_ratio"],
                "prompts_per_m": d["prompts_per_m"],
                "stops_per_trip": d["stops_per_trip"],
                "time_ratio": d["time_ratio"],
                "mean_time_s": d["mean_time_s"],
                "wall_s_per_trial": round(s.wall_s / max(1, s.trials), 3),
                "projected_200_trials_s": round(200 * s.wall_s / max(1, s.trials), 1),
            }
    # Positioning over all of a map's trips (issue 13): coverage and error distribution of the
    # valid fixes (batch workers hand back every 2nd fix and 5th track point: the same figures
    # to a few per mille).
    for m, results in trips_of_map.items():
        q = fix_quality(results)
        out[f"{m}/positioning"] = {k: q[k] for k in BATCH_FIGURES}
    navmap = load_map(map_path)
    rows = reproduce_table2(list(navmap.anchors), room_occupancy(navmap, map_path), seed=0)
    m, x, r = average(rows)
    out["table2"] = {
        "mean_cm": round(m, 1),
        "max_cm": round(x, 1),
        "rmse_cm": round(r, 1),
        "paper_mean_cm": PAPER_AVERAGE_CM[0],
        "paper_max_cm": PAPER_AVERAGE_CM[1],
        "paper_rmse_cm": PAPER_AVERAGE_CM[2],
    }
    return out
