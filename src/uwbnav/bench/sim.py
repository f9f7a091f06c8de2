"""``uwbnav bench sim``: a short simulated batch per scenario, and the Table II reproduction.

Figures: success rate, collisions, path ratio and mean trip time per scenario, wall time per
trial (the target: a 200-trial batch in under 5 minutes on a 2-core machine), and the Table II
averages beside the paper's.
"""

from __future__ import annotations

from typing import Any


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark; ``quick`` shrinks the batches for a smoke run."""
    from uwbnav.planning import load_map
    from uwbnav.sim.batch import default_workers, run_batch
    from uwbnav.sim.radio import sim_anchors
    from uwbnav.sim.table2 import PAPER_AVERAGE_CM, average, reproduce_table2
    from uwbnav.sim.trial import bundled_map, room_occupancy

    map_path = str(bundled_map("lab"))
    trials = 4 if quick else 20
    out: dict[str, Any] = {"trials_per_scenario": trials, "workers": default_workers()}
    for scenario in ("static", "rearranged"):
        s = run_batch(scenario, trials, seed=0, map_path=map_path)
        d = s.to_dict()
        out[scenario] = {
            "success_rate": d["success_rate"],
            "collisions": d["collisions"],
            "path_ratio": d["path_ratio"],
            "mean_time_s": d["mean_time_s"],
            "wall_s_per_trial": round(s.wall_s / max(1, s.trials), 3),
            "projected_200_trials_s": round(200 * s.wall_s / max(1, s.trials), 1),
        }
    navmap = load_map(map_path)
    rows = reproduce_table2(sim_anchors(navmap.anchors), room_occupancy(navmap, map_path), seed=0)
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
