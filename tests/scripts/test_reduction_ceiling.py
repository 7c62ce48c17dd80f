"""scripts/reduction_ceiling.py: the reduction against Standard with and without the stack actions' time."""

import json

import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.batch.tasks import TaskResult, save_result
from tamp.execution.report import ActionRecord, ExecutionReport
from tamp.grouping import plan_groups
from tamp.relations import get_relations
from tamp.scene import scene_to_dict
from tamp.task_plan import task_plan


def _batch(folder, fail=()):
    """Records whose executed durations are the plan's (a stand-in for executed runs); ``fail``: (seed, method)
    pairs written as failed runs."""
    totals = {}
    for seed in (1, 2, 3):
        scene = generate_sim_scene(8, 4, seed)
        rel = get_relations(scene)
        for method in ("standard", "heuristic"):
            plan = plan_groups(scene, rel, method, seed=seed)
            acts = tuple(ActionRecord(k, a.kind, a.group, a.objects, a.target, a.planned_s, a.planned_s, True)
                         for k, a in enumerate(task_plan(scene, plan).actions))
            ok = (seed, method) not in fail
            report = ExecutionReport(scene.name, method, seed, plan.groups, acts).to_dict()
            report["success"] = ok
            save_result(folder, TaskResult(f"{scene.name}__{method}", scene.name, f"{scene.name}.json", method, seed,
                                           "ok" if ok else "failed", "", report, scene_to_dict(scene), 1.0))
            totals[seed, method] = (sum(a.executed_s for a in acts),
                                    sum(a.executed_s for a in acts if a.kind == "stack"), len(plan.groups))
    return totals


def test_ceiling_adds_back_the_stack_actions_and_skips_failed_runs(tmp_path, load_script):
    script = load_script("reduction_ceiling")
    totals = _batch(tmp_path / "b", fail={(3, "heuristic"), (2, "standard")})
    out = tmp_path / "rows.json"
    assert script.main([str(tmp_path / "b"), "--methods", "heuristic", "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())
    seeds = (1,)  # seed 3's heuristic run failed and seed 2's standard one: both scenes are left out
    std = sum(totals[s, "standard"][0] for s in seeds)
    run = sum(totals[s, "heuristic"][0] for s in seeds)
    stack = sum(totals[s, "heuristic"][1] for s in seeds)
    assert stack > 0 and row["runs"] == 1 and (row["n"], row["H"]) == (8, 4)
    assert row["reduction"] == pytest.approx(1 - run / std)
    assert row["ceiling"] == pytest.approx(1 - (run - stack) / std)
    assert row["trips"] == totals[1, "heuristic"][2] and row["standard_s"] == pytest.approx(std)


def test_no_standard_runs_is_one_error_line(tmp_path, capsys, load_script):
    (tmp_path / "empty").mkdir()
    assert load_script("reduction_ceiling").main([str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_a_missing_folder_is_one_error_line(tmp_path, capsys, load_script):
    assert load_script("reduction_ceiling").main([str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "nowhere" in err[0]
