"""The beam search over the low-level MDP finds the MDP's best plan: on small problems it equals
enumerating every episode the masks allow, and its plan replays through those masks."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp.grouping.bounds import arc_model
from tamp.grouping.plan import check_groups
from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.policy.reachable import best_reachable, partial_time, remaining_bound
from tamp.policy.stacking_env import StackingEnv
from tamp.relations import get_relations

from .conftest import custom_scenes, problem_of

RULES = [(True, True, "all"), (True, True, "algorithm1"), (False, True, "all"), (False, False, "algorithm1")]


def _env(problem, semantic, layer, start):
    batch = make_batch([problem])
    layers = torch.ones_like(batch.layer) if start == "all" else batch.layer
    return StackingEnv(batch, layers, semantic_rule=semantic, layer_rule=layer)


def _every_episode(env: StackingEnv, m: int) -> float:
    """The least plan time over every episode the masks allow (depth-first)."""
    if env.all_done:
        return float(env.plan_time()[0])
    actions = torch.nonzero(env.action_mask[0, :m]).flatten()
    best = np.inf
    for a in actions:
        child = env.select(torch.zeros(1, dtype=torch.long))
        child.step(a.view(1))
        best = min(best, _every_episode(child, m))
    return best


def _replays(problem, groups, semantic, layer, start) -> bool:
    env = _env(problem, semantic, layer, start)
    for g in groups:
        for k, obj in enumerate(g):
            if not bool(env.action_mask[0, obj]) or (k == 0) != bool(env.opening[0]):
                return False
            env.step(torch.tensor([obj]))
    return env.all_done


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=custom_scenes(max_objects=7), rules=st.sampled_from(RULES))
def test_a_wide_beam_finds_the_best_episode_the_masks_allow(scene, rules):
    problem = GroupingProblem(scene, get_relations(scene, "file"))
    best = best_reachable(problem, width=100_000, semantic_rule=rules[0], layer_rule=rules[1], start_layers=rules[2])
    assert best.plan_time_s == pytest.approx(_every_episode(_env(problem, *rules), problem.m), abs=1e-9)
    check_groups(problem, best.groups)
    assert problem.plan_time(best.groups) == pytest.approx(best.plan_time_s, abs=1e-9)
    assert _replays(problem, best.groups, *rules)


@pytest.mark.parametrize("n,h,seed", [(7, 3, 0), (8, 4, 1)])
def test_on_generated_scenes_too(n, h, seed):
    problem = problem_of(n, h, seed)
    for rules in RULES:
        best = best_reachable(problem, width=100_000, semantic_rule=rules[0], layer_rule=rules[1], start_layers=rules[2])
        assert best.plan_time_s == pytest.approx(_every_episode(_env(problem, *rules), problem.m), abs=1e-9)


def test_a_narrow_beam_still_gives_a_reachable_valid_plan():
    problem = problem_of(30, 6, 3)
    narrow = best_reachable(problem, width=1)
    check_groups(problem, narrow.groups)
    assert _replays(problem, narrow.groups, True, True, "all")


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=custom_scenes(max_objects=7), first=st.integers(0, 6))
def test_the_remaining_bound_never_exceeds_the_best_completion(scene, first):
    problem = GroupingProblem(scene, get_relations(scene, "file"))
    model = arc_model(problem)
    env = _env(problem, True, True, "all")
    actions = torch.nonzero(env.action_mask[0, :problem.m]).flatten()
    env.step(actions[first % len(actions)].view(1))
    free = env.free[0, :problem.m].numpy()
    bound = float(partial_time(env, problem, model)[0]) + remaining_bound(model, free, int(env.top[0]))
    assert bound <= _every_episode(env, problem.m) + 1e-9
    assert remaining_bound(model, np.zeros(problem.m, bool), -1) == 0.0


@pytest.mark.parametrize("form", ["table", "eq20"])
def test_the_partial_time_of_a_finished_episode_is_its_plan_time(form):
    problem = problem_of(12, 4, 5, form)
    env = _env(problem, True, True, "all")
    while not env.all_done:
        env.step(torch.nonzero(env.action_mask[0, :problem.m]).flatten()[-1:])
    assert float(partial_time(env, problem, arc_model(problem))[0]) == pytest.approx(float(env.plan_time()[0]), abs=1e-9)


def test_a_selected_environment_copies_every_field_and_shares_no_state():
    problem = problem_of(8, 4, 1)
    env = _env(problem, True, True, "all")
    env.step(torch.nonzero(env.action_mask[0, :problem.m]).flatten()[:1])
    copy = env.select(torch.tensor([0, 0]))
    assert set(vars(copy)) == set(vars(env))
    copy.step(torch.nonzero(copy.action_mask[0, :problem.m]).flatten()[:1].repeat(2))
    assert len(env.actions) == 1 and len(copy.actions) == 2  # stepping the copy leaves the original


def test_bad_arguments_are_refused():
    problem = problem_of(7, 3, 0)
    with pytest.raises(ValueError):
        best_reachable(problem, width=0)
    with pytest.raises(ValueError):
        best_reachable(problem, start_layers="policy")
