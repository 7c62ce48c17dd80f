"""Training and evaluation scene pools from the reproducible generator (tamp.generator.dataset)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tamp.generator import DEFAULT_CHAIN_FRACTION, dataset
from tamp.grouping.problem import GroupingProblem
from tamp.relations import get_relations


def parse_settings(texts: Sequence[str]) -> list[tuple[int, int]]:
    """``["50x8", ...]`` as (n, H) pairs; ValueError naming the first that is not n x H with
    1 <= H <= 8 and n >= H."""
    out = []
    for text in texts:
        try:
            n, h = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise ValueError(f"{text!r} is not n x H like 50x8") from None
        if not 1 <= h <= 8 or n < h:
            raise ValueError(f"{text!r}: need 1 <= H <= 8 and n >= H")
        out.append((n, h))
    return out


def problems_for(
    split: str, n: int, height: int, count: int, start: int = 0, chain_fraction: float = DEFAULT_CHAIN_FRACTION
) -> list[GroupingProblem]:
    """``count`` problems of one (split, n, H) setting with rule relations, arrays pre-computed."""
    out = []
    for scene in dataset(split, n, height, count, start=start, chain_fraction=chain_fraction):
        p = GroupingProblem(scene, get_relations(scene))
        _ = p.dag, p.distances, p.semantic_index
        out.append(p)
    return out


def mixed_pool(
    split: str,
    size: int,
    n_range: Sequence[int],
    h_range: Sequence[int],
    seed: int,
    chain_fraction: float = DEFAULT_CHAIN_FRACTION,
) -> list[GroupingProblem]:
    """``size`` problems with n and H drawn uniformly from the inclusive ranges (n >= H)."""
    rng = np.random.default_rng(seed)
    counters: dict[tuple[int, int], int] = {}
    pool = []
    for _ in range(size):
        h = int(rng.integers(h_range[0], h_range[1] + 1))
        n = int(rng.integers(max(n_range[0], h), n_range[1] + 1))
        k = counters.get((n, h), 0)
        counters[(n, h)] = k + 1
        pool.extend(problems_for(split, n, h, 1, start=k, chain_fraction=chain_fraction))
    return pool
