"""Base drives between standing poses round a scene's table: timed duration with the ring routes
(tamp.skills.routes) against the sampling planner alone, on the same pairs in one run.

    python scripts/drive_round_table.py scene.json [--pairs 60] [--seed 0] [--json out.json]

Standing poses are the world's (`World.base_poses_near`) near random points on the table; each
pair is driven with the arm at home, once with the routes and once without (RRTConnect, the same
OMPL seed for both), and the drives that change sides of the table are summarised (the others
are straight lines either way).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np


def measure(scene_path: str, pairs: int, seed: int) -> list[dict]:
    from scenes.world import World
    from tamp.motion.planning import PlanningFailure, seed_planners
    from tamp.scene import load_scene
    from tamp.skills import MotionPlanner
    from tamp.skills.candidates import side_of

    rng = np.random.default_rng(seed)
    rows = []
    with World(load_scene(scene_path)) as w:
        t = w.layout.table
        points = [np.array([rng.uniform(-t.size[0] / 2, t.size[0] / 2) + t.center[0],
                            rng.uniform(-0.3, 0.3) * t.size[1] + t.center[1]]) for _ in range(max(2, pairs // 4))]
        poses = [p for xy in points for p in w.base_poses_near(xy, "table")[:2]]
        home = w.config.home
        for _ in range(pairs):
            a, b = poses[rng.integers(len(poses))], poses[rng.integers(len(poses))]
            w.set_robot(base=a, arm=home)
            free = MotionPlanner(w).checker("base")
            if not (free(a) and free(b)):
                continue
            row = {"start": a.round(3).tolist(), "goal": b.round(3).tolist(), "cross_side": side_of(w, a) != side_of(w, b)}
            for label, routes in (("routes", True), ("sampled", False)):
                seed_planners(seed + 1)
                w.set_robot(base=a, arm=home)
                mp = MotionPlanner(w)
                if not routes:
                    mp.routes = None
                try:
                    m = mp.drive(b, mp.checker("base"), "probe")
                except PlanningFailure as exc:
                    row[label] = {"failed": str(exc)[:80]}
                    continue
                if m is None:
                    break
                row[label] = {"duration_s": m.motion.trajectory.duration, "waypoints": len(m.motion.path.waypoints),
                              "planner": m.motion.path.stats.planner, "plan_s": m.motion.plan_s}
            if "routes" in row and "sampled" in row:
                rows.append(row)
    return rows


def summary(rows: list[dict]) -> dict:
    out = {}
    for cross in (True, False):
        sub = [r for r in rows if r["cross_side"] == cross and "duration_s" in r["routes"] and "duration_s" in r["sampled"]]
        if not sub:
            continue
        key = "cross_side" if cross else "same_side"
        out[key] = {"drives": len(sub)}
        for label in ("sampled", "routes"):
            d = [r[label]["duration_s"] for r in sub]
            n = [r[label]["waypoints"] for r in sub]
            out[key][label] = {"mean_s": round(statistics.mean(d), 2), "min_s": round(min(d), 2),
                               "max_s": round(max(d), 2), "waypoints": [min(n), max(n)]}
        out[key]["ratio_of_means"] = round(out[key]["routes"]["mean_s"] / out[key]["sampled"]["mean_s"], 3)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--pairs", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = measure(args.scene, args.pairs, args.seed)
    result = {"scene": args.scene, "pairs": args.pairs, "seed": args.seed, "summary": summary(rows), "drives": rows}
    print(json.dumps(result["summary"], indent=2))
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
