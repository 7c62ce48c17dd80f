"""scripts/bench_execution.py's summary and scripts/profile_run.py's buckets (pure parts, fast)."""

import cProfile
import pstats

import numpy as np


def _row(tree, scene, method, planned, executed, ok=True, stack=None):
    return {"tree": tree, "scene": scene, "method": method, "success": ok, "planned_s": planned,
            "executed_s": executed, "stack_median_s": stack, "wall_s": 1.0, "cpu_s": 1.0, "checks": 3,
            "checks_failed": 0, "rc": 0 if ok else 1, "failure": "" if ok else "boom"}


def test_summary_reports_reductions_only_where_both_methods_succeed(load_script):
    bench = load_script("bench_execution")
    rows = [_row("a", "s1", "standard", 200.0, 300.0), _row("a", "s1", "hrl", 100.0, 200.0, stack=5.0),
            _row("a", "s2", "standard", 200.0, 300.0), _row("a", "s2", "hrl", 90.0, 10.0, ok=False, stack=3.0),
            _row("b", "s1", "standard", 1.0, 1.0)]
    text = "\n".join(bench.summarise(rows, "a"))
    assert "s1: hrl vs standard planned reduction 50.0 %, executed 33.3 % (gap 16.7 points)" in text
    assert "s2: hrl vs standard" not in text  # hrl failed there
    assert "FAILED: boom" in text
    assert "median stack action over scenes: 4.00 s" in text
    assert text.count("| s1 |") == 2  # tree b's row is not in tree a's table


def test_profile_buckets_count_ik_time_and_nothing_else(load_script):
    from robots.config import arm_limits
    from robots.ik import solve_ik
    from robots.kinematics import rot_x, transform

    profile = load_script("profile_run")
    empty = cProfile.Profile()
    empty.enable()
    empty.disable()
    assert set(profile.buckets(pstats.Stats(empty)).values()) == {0.0}  # nothing ran: every bucket is zero
    p = cProfile.Profile()
    p.enable()
    solve_ik(transform(rot_x(np.pi), (0.55, 0.1, 0.78)), (0.0, 0.0, 0.0), arm_limits())
    p.disable()
    b = profile.buckets(pstats.Stats(p))
    assert b["IK (incl. its collision checks)"] > 0
    assert b["physics (stepSimulation)"] == 0 and b["grouping + task plan"] == 0
