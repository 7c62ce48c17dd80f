"""Shared builder for the grouping tests: a generated scene's problem with rule relations."""

from __future__ import annotations

from tamp.generator import generate_scene
from tamp.grouping.problem import GroupingProblem
from tamp.relations import get_relations


def problem_of(n: int, height: int, seed: int, time_form: str = "table") -> GroupingProblem:
    """The grouping problem of generator scene (n, height, seed) in ``time_form``."""
    return GroupingProblem(generate_scene(n, height, seed), get_relations(generate_scene(n, height, seed)), time_form)
