"""Scene generator for the paper's setting (Sec. III-A) with an exact maximum stack height H.

n objects at uniform random positions on a ``table_size`` tabletop (units), the target L1 = 7
units away, unit speeds, 1 s per object. The longest support chain among the objects equals H:
identical categories never stack (footprints strictly shrink up a stack), so the longest chain
among objects is the longest chain among the categories present. We pick a random H-chain of
categories, add other categories in random order while the category chain stays <= H, then draw
the remaining objects: each from the H-chain's categories with probability ``chain_fraction``,
otherwise uniformly from all chosen categories. ``chain_fraction`` is calibrated against the
paper's stack counts (``scripts/calibrate_generator.py``, docs/scenes.md); 0 is the uniform mix.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tamp.catalogue import CATALOGUE, category_support_matrix, max_catalogue_height
from tamp.dag import longest_chain
from tamp.scene import Scene, SceneObject, SceneParams

DEFAULT_TABLE_SIZE = (6.0, 6.0)
# Inferred, not stated in the paper: in Table I, Random's stacks average ~3 units per hop, the mean
# distance between uniform points in a ~6 unit square (0.52 * side). Documented in docs/scenes.md.
WEIGHT_JITTER = 0.10
DEFAULT_CHAIN_FRACTION = 0.5
"""Calibrated: the exact optimum's mean N_g then matches the paper's best rows (BENCHMARKS.md)."""
SPLIT_OFFSETS = {"train": 1_000_003, "test": 2_000_003, "val": 3_000_017}


def _random_chain(rng: np.random.Generator, names: list[str], s: np.ndarray, height: int) -> list[int]:
    """A uniformly random chain of exactly ``height`` categories (counting DP + sampling)."""
    k = len(names)
    # ways[h][i]: number of chains of length h starting (at the bottom) with category i
    ways = np.zeros((height + 1, k), dtype=float)
    ways[1] = 1.0
    for h in range(2, height + 1):
        ways[h] = s @ ways[h - 1]
    if ways[height].sum() == 0:
        raise ValueError(f"the catalogue has no support chain of height {height}")
    chain = [int(rng.choice(k, p=ways[height] / ways[height].sum()))]
    for h in range(height - 1, 0, -1):
        nxt = s[chain[-1]] * ways[h]
        chain.append(int(rng.choice(k, p=nxt / nxt.sum())))
    return chain


def choose_categories(rng: np.random.Generator, height: int) -> list[str]:
    """A set of categories whose longest support chain is exactly ``height``."""
    names = sorted(CATALOGUE)
    s = category_support_matrix(names)
    chosen = _random_chain(rng, names, s, height)
    for c in rng.permutation(len(names)).tolist():
        if c in chosen:
            continue
        trial = [*chosen, c]
        if longest_chain(s[np.ix_(trial, trial)]) <= height:
            chosen = trial
    return [names[c] for c in chosen]


def _draw_rest(rng: np.random.Generator, cats: list[str], height: int, count: int, chain_fraction: float) -> list[str]:
    """Categories of the objects beyond the H-chain; ``chain_fraction`` = 0 is the uniform mix."""
    uniform = rng.integers(0, len(cats), size=count)
    if chain_fraction == 0.0:
        return [cats[i] for i in uniform]
    on_chain = rng.random(count) < chain_fraction
    chain_pick = rng.integers(0, height, size=count)
    return [cats[int(c) if on else int(u)] for u, c, on in zip(uniform, chain_pick, on_chain, strict=True)]


def generate_scene(
    n_objects: int,
    max_height: int,
    seed: int,
    *,
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE,
    params: SceneParams | None = None,
    name: str | None = None,
    chain_fraction: float = DEFAULT_CHAIN_FRACTION,
) -> Scene:
    """One random scene with ``n_objects`` objects and longest support chain ``max_height``."""
    limit = max_catalogue_height()
    if not 1 <= max_height <= limit:
        raise ValueError(f"max height must be in 1..{limit} for this catalogue, got {max_height}")
    if n_objects < max_height:
        raise ValueError(f"need at least max_height = {max_height} objects, got {n_objects}")
    if not 0.0 <= chain_fraction <= 1.0:
        raise ValueError(f"chain fraction must be in [0, 1], got {chain_fraction}")
    rng = np.random.default_rng(seed)
    cats = choose_categories(rng, max_height)
    chain_part = cats[:max_height]
    drawn = chain_part + _draw_rest(rng, cats, max_height, n_objects - max_height, chain_fraction)
    order = rng.permutation(n_objects)
    drawn = [drawn[i] for i in order]
    xy = rng.uniform((0.0, 0.0), table_size, size=(n_objects, 2))
    jitter = rng.uniform(1 - WEIGHT_JITTER, 1 + WEIGHT_JITTER, size=n_objects)
    counters: dict[str, int] = {}
    objects = []
    for k, cat in enumerate(drawn):
        idx = counters.get(cat, 0)
        counters[cat] = idx + 1
        objects.append(
            SceneObject(
                id=f"{cat}_{idx}",
                category=cat,
                position=(round(float(xy[k, 0]), 4), round(float(xy[k, 1]), 4)),
                weight=round(float(CATALOGUE[cat].mass * jitter[k]), 4),
            )
        )
    return Scene(
        name=name or f"n{n_objects}_h{max_height}_s{seed}",
        params=params or SceneParams(),
        objects=tuple(objects),
        layout={"kind": "abstract", "table_size": list(table_size)},
    )


def dataset_seed(split: str, n_objects: int, max_height: int, index: int) -> int:
    """Seed of scene ``index`` in a dataset; train, val and test never share a seed."""
    if split not in SPLIT_OFFSETS:
        raise ValueError(f"unknown split {split!r}; use one of {sorted(SPLIT_OFFSETS)}")
    return SPLIT_OFFSETS[split] * 1000 + n_objects * 100_000_000 + max_height * 10_000_000 + index


def dataset(
    split: str,
    n_objects: int,
    max_height: int,
    count: int,
    start: int = 0,
    chain_fraction: float = DEFAULT_CHAIN_FRACTION,
) -> Iterator[Scene]:
    """The reproducible dataset: scenes ``start .. start+count-1`` of a (split, n, H) setting."""
    for index in range(start, start + count):
        seed = dataset_seed(split, n_objects, max_height, index)
        yield generate_scene(n_objects, max_height, seed, name=f"{split}_n{n_objects}_h{max_height}_{index:05d}",
                             chain_fraction=chain_fraction)
