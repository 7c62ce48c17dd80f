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
