"""The task layer: action order per stack, durations that sum to the time model, JSON round trip."""

import pytest

from tamp.generator import generate_scene
from tamp.grouping import plan_groups
from tamp.relations import get_relations
from tamp.task_plan import TaskPlan, task_plan


@pytest.mark.parametrize("form", ["table", "eq20"])
def test_actions_sum_to_plan_time(form):
    scene = generate_scene(30, 6, 4)
    plan = plan_groups(scene, get_relations(scene), "heuristic", time_form=form)
    tp = task_plan(scene, plan, form)
    assert tp.planned_total_s == pytest.approx(plan.plan_time_s, rel=1e-12)
    assert TaskPlan.from_dict(tp.to_dict()) == tp


def test_action_sequence_of_one_stack():
    scene = generate_scene(12, 4, 1)
    plan = plan_groups(scene, get_relations(scene), "heuristic")
    tp = task_plan(scene, plan)
    first = plan.groups[0]
    kinds = [a.kind for a in tp.actions if a.group == 0]
    assert kinds == ["stack"] * (len(first) - 1) + ["grasp_stack", "transport", "place", "return"]
    stacks = [a for a in tp.actions if a.group == 0 and a.kind == "stack"]
    assert [(a.objects[0], a.target) for a in stacks] == list(zip(first[1:], first[:-1], strict=True))
    assert tp.actions[-1].kind == "place"  # no return trip after the last stack
    assert sum(a.kind == "return" for a in tp.actions) == plan.n_groups - 1
