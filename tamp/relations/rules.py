"""The offline rule base: support and semantic relations of a scene from catalogue attributes.

Object i can carry object j when their categories satisfy the support rules of
:func:`tamp.catalogue.category_supports` (docs/relations.md), with j's weight from the scene.
"""

from __future__ import annotations

import numpy as np

from tamp.catalogue import CATALOGUE, SEMANTIC_CATEGORY_PAIRS, category_supports
from tamp.relations.model import Relations
from tamp.scene import Scene


def support_matrix(scene: Scene) -> np.ndarray:
    """S for a scene whose categories are all in the catalogue."""
    cats = [CATALOGUE[o.category] for o in scene.objects]
    m = scene.m
    s = np.zeros((m, m), dtype=np.int64)
    for i in range(m):
        for j in range(m):
            if i != j:
                s[i, j] = int(category_supports(cats[i], cats[j], scene.objects[j].weight))
    return s


def semantic_pairs(scene: Scene) -> list[tuple[str, str]]:
    """Pair each object with its nearest free partner per SEMANTIC_CATEGORY_PAIRS (cup-lid, ...).

    Greedy by distance (ties by index), each object in at most one pair per category pair.
    """
    pos = scene.positions()
    pairs: list[tuple[str, str]] = []
    for below_cat, above_cat in SEMANTIC_CATEGORY_PAIRS:
        below = [k for k, o in enumerate(scene.objects) if o.category == below_cat]
        above = [k for k, o in enumerate(scene.objects) if o.category == above_cat]
        used_b: set[int] = {scene.index_of()[b] for b, _ in pairs}
        used_a: set[int] = {scene.index_of()[a] for _, a in pairs}
        candidates = sorted(
            (float(np.linalg.norm(pos[b] - pos[a])), b, a)
            for b in below
            for a in above
            if b not in used_b and a not in used_a
        )
        for _, b, a in candidates:
            if b in used_b or a in used_a:
                continue
            pairs.append((scene.objects[b].id, scene.objects[a].id))
            used_b.add(b)
            used_a.add(a)
    return pairs


def rule_relations(scene: Scene) -> Relations:
    """Relations from the rule base (deterministic, offline)."""
    return Relations.from_arrays(support_matrix(scene), semantic_pairs(scene), oracle="rules")
