"""Every decode of every policy kind, greedy or sampled, is a valid plan priced exactly like plan_time."""

from __future__ import annotations

import numpy as np
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tamp.grouping.plan import check_groups
from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.relations import get_relations

from .conftest import custom_scenes, problem_of, tiny_policy

POLICIES = {
    "hrl": tiny_policy("hrl", semantic_rule=True, layer_rule=True, close_action=True),
    "hrl-printed": tiny_policy("hrl", semantic_rule=True, layer_rule=True),
    "amrl": tiny_policy("amrl", close_action=True),
    "capam": tiny_policy("capam", relaxation_hint=False),
}


def _check(problems, rollout):
    for p, groups, t in zip(problems, rollout.groups, rollout.plan_time.tolist(), strict=True):
        check_groups(p, groups)
        assert abs(p.plan_time(groups) - t) < 1e-9


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    sizes=st.lists(st.tuples(st.integers(1, 24), st.integers(1, 8), st.integers(0, 10_000)), min_size=1, max_size=4),
    kind=st.sampled_from(sorted(POLICIES)),
    mode=st.sampled_from(["greedy", "sample"]),
    form=st.sampled_from(["table", "eq20"]),
)
def test_generated_scenes_of_mixed_sizes_decode_to_valid_plans(sizes, kind, mode, form):
    problems = [problem_of(max(n, h), h, seed, form) for n, h, seed in sizes]
    with torch.no_grad():
        r = POLICIES[kind].rollout(make_batch(problems), mode, gen=torch.Generator().manual_seed(1))
    _check(problems, r)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes=st.lists(custom_scenes(), min_size=1, max_size=3), kind=st.sampled_from(sorted(POLICIES)), mode=st.sampled_from(["greedy", "sample"]))
def test_custom_support_matrices_decode_to_valid_plans(scenes, kind, mode):
    problems = [GroupingProblem(s, get_relations(s, "file")) for s in scenes]
    with torch.no_grad():
        r = POLICIES[kind].rollout(make_batch(problems), mode, gen=torch.Generator().manual_seed(2))
    _check(problems, r)


def test_stage_one_heuristic_stacker_decodes_valid_plans():
    problems = [problem_of(n, h, s) for n, h, s in ((9, 4, 0), (30, 6, 1), (50, 8, 2))]
    with torch.no_grad():
        r = POLICIES["hrl"].rollout(make_batch(problems), "sample", low_mode="heuristic", gen=torch.Generator().manual_seed(0))
    _check(problems, r)


def test_batched_decode_equals_one_by_one_decode():
    problems = [problem_of(n, h, s) for n, h, s in ((12, 4, 3), (40, 7, 4), (20, 5, 5))]
    with torch.no_grad():
        together = POLICIES["hrl"].rollout(make_batch(problems), "greedy")
        alone = [POLICIES["hrl"].rollout(make_batch([p]), "greedy") for p in problems]
    assert together.groups == [a.groups[0] for a in alone]
    assert np.allclose(together.plan_time.numpy(), [a.plan_time.item() for a in alone])
