"""Base drives between standing poses round a scene's table, and between the table and the
cabinet: timed duration with the routes (tamp.skills.routes: ring and exit routes) against the
sampling planner alone, on the same pairs in one run.

    python scripts/drive_round_table.py scene.json [--pairs 60] [--cabinet-pairs 0] [--seed 0] [--json out.json]

Standing poses are the world's (`World.base_poses_near`) near random points on the table (and,
with ``--cabinet-pairs``, near random cabinet slots); each pair is driven with the arm at home,
once with the routes and once without (RRTConnect, the same OMPL seed for both), and summarised
by kind: drives that change sides of the table, drives along one side (straight lines either
way) and drives between the table and the cabinet (either way).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np


def measure(scene_path: str, pairs: int, seed: int, cabinet_pairs: int = 0) -> list[dict]:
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
                            rng.uniform(-0.3, 0.3) * t.size[1] + t.center[1]]) for _ in range(max(2, (pairs + cabinet_pairs) // 4))]
        poses = [p for xy in points for p in w.base_poses_near(xy, "table")[:2]]
        slots = list(w.layout.slots.values())
        at_cabinet = [w.base_poses_near(slots[rng.integers(len(slots))], "cabinet")[0] for _ in range(cabinet_pairs)]
        home = w.config.home
        jobs = [(poses[rng.integers(len(poses))], poses[rng.integers(len(poses))], False) for _ in range(pairs)]
        for c in at_cabinet:
            a = poses[rng.integers(len(poses))]
            jobs.append((a, c, True) if rng.integers(2) == 0 else (c, a, True))
        for a, b, cabinet in jobs:
            w.set_robot(base=a, arm=home)
            free = MotionPlanner(w).checker("base")
            if not (free(a) and free(b)):
                continue
            row = {"start": a.round(3).tolist(), "goal": b.round(3).tolist(),
                   "cross_side": not cabinet and side_of(w, a) != side_of(w, b), "cabinet": cabinet}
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


def _kind(row: dict) -> str:
    return "cabinet" if row.get("cabinet") else "cross_side" if row["cross_side"] else "same_side"


def summary(rows: list[dict]) -> dict:
    out = {}
    for key in ("cross_side", "same_side", "cabinet"):
        sub = [r for r in rows if _kind(r) == key and "duration_s" in r["routes"] and "duration_s" in r["sampled"]]
        if not sub:
            continue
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
    ap.add_argument("--cabinet-pairs", type=int, default=0, help="drives between the table and the cabinet")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.pairs < 0 or args.cabinet_pairs < 0 or args.pairs + args.cabinet_pairs == 0:
        print("error: --pairs and --cabinet-pairs: counts >= 0, at least one pair in all", file=sys.stderr)
        return 2
    rows = measure(args.scene, args.pairs, args.seed, args.cabinet_pairs)
    result = {"scene": args.scene, "pairs": args.pairs, "cabinet_pairs": args.cabinet_pairs, "seed": args.seed,
              "summary": summary(rows), "drives": rows}
    print(json.dumps(result["summary"], indent=2))
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
