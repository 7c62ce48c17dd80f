"""Shared builders for the policy tests: small scenes, problems and tiny untrained policies."""

from __future__ import annotations

import pytest
import torch
from hypothesis import strategies as st

from tamp.generator import generate_scene
from tamp.grouping.problem import GroupingProblem
from tamp.policy.config import PolicyConfig
from tamp.policy.model import GroupingPolicy
from tamp.relations import get_relations
from tamp.scene import scene_from_dict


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


@st.composite
def custom_scenes(draw, max_objects: int = 14):
    """Scenes with their own random acyclic support matrix, weights and semantic pairs."""
    m = draw(st.integers(1, max_objects))
    order = draw(st.permutations(list(range(m))))
    w_max = draw(st.floats(0.5, 4.0))
    objects = [
        {"id": f"o{k}", "category": "thing", "position": [draw(st.floats(-5, 5)), draw(st.floats(-5, 5))], "weight": draw(st.floats(0.01, w_max))}
        for k in range(m)
    ]
    rank = {o: r for r, o in enumerate(order)}
    support = [[int(rank[i] < rank[j] and draw(st.booleans())) for j in range(m)] for i in range(m)]
    pairs = [[f"o{i}", f"o{j}"] for i in range(m) for j in range(m) if support[i][j] and draw(st.integers(0, 5)) == 0]
    doc = {"format": "tamp-scene/1", "params": {"W_max": w_max, "L1": draw(st.floats(1, 10))}, "objects": objects, "support": support, "semantic": pairs}
    return scene_from_dict(doc)
