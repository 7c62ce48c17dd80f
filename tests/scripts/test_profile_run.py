"""scripts/profile_run.py sums cProfile entries by (file, function): each must still exist, or its
bucket silently reads 0 s (the grouping bucket did after plan_scene stopped doing the planning)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_every_bucket_entry_point_is_a_function_of_its_file(load_script):
    script = load_script("profile_run")
    for bucket, entries in script.BUCKETS.items():
        for path, name in entries:
            if path == "~":  # a C built-in
                continue
            tree = ast.parse((ROOT / path).read_text())
            defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}
            assert name in defined, f"{bucket}: {path} defines no {name}()"


def test_the_grouping_bucket_is_where_the_run_plans():
    """The run's symbolic half (relations, grouping, task plan) is _plan_with_relations."""
    src = (ROOT / "tamp/execution/runner.py").read_text()
    body = src.split("def _plan_with_relations", 1)[1].split("\ndef ", 1)[0]
    assert "plan_groups(" in body and "task_plan(" in body


def test_wall_buckets_time_each_entry_points_outermost_calls_and_put_the_functions_back(load_script):
    """--wall: every binding of an entry point is wrapped (here pipeline's imported plan_joint_path
    and the timing it calls), each bucket counts its outermost calls, and all is restored after."""
    import numpy as np
    import pybullet

    import tamp.motion.pipeline as pipeline
    import tamp.motion.planning as planning
    from robots.config import arm_limits, load_robot_config

    script = load_script("profile_run")
    before = (planning.plan_joint_path, pipeline.plan_joint_path, pybullet.stepSimulation)
    home = np.asarray(load_robot_config().home, dtype=float)
    with script.wall_buckets() as b:
        assert pipeline.plan_joint_path is not before[1] and pybullet.stepSimulation is not before[2]
        pipeline.plan_timed_joint_motion(home, home + 0.2, lambda q: True, arm_limits())
        pipeline.plan_timed_joint_motion(home + 0.2, home, lambda q: True, arm_limits())
    planning_bucket = "OMPL + Cartesian planning (incl. collision)"
    assert b[planning_bucket][1] == 2 and b[planning_bucket][0] > 0.0
    assert b["trajectory timing (incl. blend re-checks)"][1] >= 2
    assert b["physics (stepSimulation)"] == [0.0, 0]
    assert (planning.plan_joint_path, pipeline.plan_joint_path, pybullet.stepSimulation) == before
