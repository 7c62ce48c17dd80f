"""Shared builders for the policy tests: small scenes, problems and tiny untrained policies."""

from __future__ import annotations

import pytest
import torch

from tamp.generator import generate_scene
from tamp.grouping.problem import GroupingProblem
from tamp.policy.config import PolicyConfig
from tamp.policy.model import GroupingPolicy
from tamp.relations import get_relations


def problem_of(n: int, height: int, seed: int, time_form: str = "table") -> GroupingProblem:
    scene = generate_scene(n, height, seed)
    return GroupingProblem(scene, get_relations(scene), time_form)


def tiny_policy(kind: str, seed: int = 0, **overrides) -> GroupingPolicy:
    torch.manual_seed(seed)
    cfg = PolicyConfig(kind=kind, dim=16, heads=2, ff_hidden=32, capsule_layers=1, **overrides)
    return GroupingPolicy(cfg).eval()


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)
