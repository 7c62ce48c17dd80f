"""Validate and repair a raw relation list (e.g. an LLM's answer) deterministically, never silently.

A raw item is ``{"a": ID, "relation": "above" | "below", "b": ID}`` (or ``[a, relation, b]``):
``a above b`` means a rests directly on b (b carries a), ``a below b`` means a carries b. Items
become (below_id, above_id) pairs; every item dropped or changed yields one note. The rules, in
the order they run (docs/relations.md):

1. malformed items, labels outside {above, below}, unknown ids and self-pairs are dropped;
   repeated pairs are counted once;
2. mutual pairs (i carries j and j carries i): one direction is dropped;
3. longer support cycles: while S has a cycle, one edge of that cycle is dropped.

Which edge of a conflict goes: the one the catalogue's footprint rule contradicts most (an upper
object whose footprint is not strictly smaller than its supporter's; score = footprint(upper) -
footprint(lower), only when both categories are in the catalogue); if no edge is contradicted,
the edge whose (below_id, above_id) is lexicographically greatest among the edges the catalogue
cannot judge (a category outside it), or among all edges when it can judge them all.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tamp.catalogue import CATALOGUE
from tamp.dag import find_cycle

LABELS: tuple[str, ...] = ("above", "below")

Pair = tuple[str, str]


@dataclass(frozen=True)
class RepairedPairs:
    """(below_id, above_id) pairs that survived validation, and a note for every repair."""

    pairs: tuple[Pair, ...]
    notes: tuple[str, ...]


@dataclass(frozen=True)
class RepairedSupport:
    """An acyclic 0/1 support matrix in object order, and a note for every repair."""

    support: np.ndarray
    notes: tuple[str, ...]


def _describe(item: Any) -> str:
    text = repr(item)
    return text if len(text) <= 80 else text[:77] + "..."


def _fields(item: Any) -> tuple[Any, Any, Any] | None:
    if isinstance(item, dict):
        if not {"a", "relation", "b"} <= set(item):
            return None
        return item["a"], item["relation"], item["b"]
    if isinstance(item, (list, tuple)) and len(item) == 3:
        return item[0], item[1], item[2]
    return None


def orient_items(items: Sequence[Any], field: str, ids: Sequence[str]) -> RepairedPairs:
    """Turn raw {a, relation, b} items into unique (below_id, above_id) pairs; note each drop.

    Labels are compared after stripping whitespace and lower-casing ("Above " is "above").
    """
    known = set(ids)
    pairs: list[Pair] = []
    first_seen: dict[Pair, int] = {}
    notes: list[str] = []
    for k, item in enumerate(items):
        where = f"{field}[{k}]"
        parts = _fields(item)
        if parts is None:
            notes.append(f"{where}: dropped {_describe(item)}: expected {{\"a\": id, \"relation\": \"above\" or \"below\", \"b\": id}}")
            continue
        a, relation, b = parts
        label = relation.strip().lower() if isinstance(relation, str) else relation
        if label not in LABELS:
            notes.append(f"{where}: dropped {_describe(item)}: relation {relation!r} is not one of {', '.join(LABELS)}")
            continue
        bad = [x for x in (a, b) if not isinstance(x, str) or x not in known]
        if bad:
            notes.append(f"{where}: dropped {_describe(item)}: unknown object id {bad[0]!r} (not in the scene)")
            continue
        if a == b:
            what = "an object cannot support itself" if field == "support" else "an object cannot pair with itself"
            notes.append(f"{where}: dropped {a} {label} {b}: {what}")
            continue
        pair = (b, a) if label == "above" else (a, b)
        if pair in first_seen:
            notes.append(f"{where}: {pair[1]} on {pair[0]} repeats {field}[{first_seen[pair]}]; counted once")
            continue
        first_seen[pair] = k
        pairs.append(pair)
    return RepairedPairs(pairs=tuple(pairs), notes=tuple(notes))


def footprint_contradiction(lower_category: str, upper_category: str) -> float | None:
    """footprint(upper) - footprint(lower) [m] when both are catalogue categories, else None.

    A value >= 0 means the catalogue's rule 2 (an upper object is strictly smaller) is violated.
    """
    lower, upper = CATALOGUE.get(lower_category), CATALOGUE.get(upper_category)
    if lower is None or upper is None:
        return None
    return upper.footprint - lower.footprint


def choose_edge_to_drop(edges: Sequence[Pair], category_of: dict[str, str]) -> tuple[Pair, str]:
    """The edge of a conflict to drop by the module's rule, and the reason in words."""
    scores = {edge: footprint_contradiction(category_of[edge[0]], category_of[edge[1]]) for edge in edges}
    contradicted = {edge: score for edge, score in scores.items() if score is not None and score >= 0}
    if contradicted:
        worst = max(contradicted.values())
        tied = [edge for edge, score in contradicted.items() if score == worst]
        lower, upper = max(tied)
        fl, fu = CATALOGUE[category_of[lower]].footprint, CATALOGUE[category_of[upper]].footprint
        reason = (
            f"footprint rule: {upper} ({category_of[upper]}, {fu:.3f} m) is not smaller than "
            f"{lower} ({category_of[lower]}, {fl:.3f} m)"
        )
        return (lower, upper), reason + ("; lexicographic tie-break" if len(tied) > 1 else "")
    unjudged = [edge for edge, score in scores.items() if score is None]
    pool = unjudged or list(edges)
    return max(pool), (
        "no edge contradicts the catalogue footprint rule; the lexicographically greatest "
        "(below, above) pair" + (" among those with a category outside the catalogue" if unjudged else "") + " goes"
    )


def _break_mutual(pairs: Sequence[Pair], category_of: dict[str, str], field: str) -> tuple[list[Pair], list[str]]:
    present = set(pairs)
    dropped: set[Pair] = set()
    notes: list[str] = []
    for lower, upper in sorted(present):
        if lower < upper and (upper, lower) in present:
            edge, reason = choose_edge_to_drop([(lower, upper), (upper, lower)], category_of)
            kept = (edge[1], edge[0])
            verb = "carries" if field == "support" else "below"
            notes.append(
                f"{field}: mutual {lower} <-> {upper}: kept {kept[0]} {verb} {kept[1]}, "
                f"dropped {edge[0]} {verb} {edge[1]} ({reason})"
            )
            dropped.add(edge)
    return [p for p in pairs if p not in dropped], notes


def resolve_support(pairs: Sequence[Pair], ids: Sequence[str], categories: Sequence[str]) -> RepairedSupport:
    """S from (below_id, above_id) pairs: mutual pairs and longer cycles broken by the module's rule."""
    category_of = dict(zip(ids, categories, strict=True))
    index = {oid: k for k, oid in enumerate(ids)}
    kept, notes = _break_mutual(pairs, category_of, "support")
    m = len(ids)
    s = np.zeros((m, m), dtype=np.int64)
    for lower, upper in kept:
        s[index[lower], index[upper]] = 1
    while (cycle := find_cycle(s)) is not None:
        edges = [(ids[cycle[k]], ids[cycle[(k + 1) % len(cycle)]]) for k in range(len(cycle))]
        edge, reason = choose_edge_to_drop(edges, category_of)
        loop = " -> ".join([*(ids[i] for i in cycle), ids[cycle[0]]])
        notes.append(f"support: cycle {loop} (each carries the next): dropped {edge[0]} carries {edge[1]} ({reason})")
        s[index[edge[0]], index[edge[1]]] = 0
    return RepairedSupport(support=s, notes=tuple(notes))


def resolve_semantic(pairs: Sequence[Pair], ids: Sequence[str], categories: Sequence[str]) -> RepairedPairs:
    """Semantic (below_id, above_id) pairs with mutual pairs resolved by the module's rule."""
    category_of = dict(zip(ids, categories, strict=True))
    kept, notes = _break_mutual(pairs, category_of, "semantic")
    return RepairedPairs(pairs=tuple(kept), notes=tuple(notes))


@dataclass(frozen=True)
class RepairedRelations:
    """The outcome of :func:`repair_relations`: acyclic S, semantic pairs and every repair note."""

    support: np.ndarray
    semantic: tuple[Pair, ...]
    notes: tuple[str, ...]


def repair_relations(
    support_items: Sequence[Any], semantic_items: Sequence[Any], ids: Sequence[str], categories: Sequence[str]
) -> RepairedRelations:
    """Validate and repair raw support and semantic items for objects ``ids`` (scene order)."""
    oriented = orient_items(support_items, "support", ids)
    support = resolve_support(oriented.pairs, ids, categories)
    sem_oriented = orient_items(semantic_items, "semantic", ids)
    semantic = resolve_semantic(sem_oriented.pairs, ids, categories)
    return RepairedRelations(
        support=support.support,
        semantic=semantic.pairs,
        notes=oriented.notes + support.notes + sem_oriented.notes + semantic.notes,
    )
