"""The object catalogue (everyday tableware with real-world sizes, masses and support attributes)
and its support rules: the one home of both, below the scenes, the relations and the generator.

Sizes are metres, masses kilograms. ``base`` is the size of the contact patch that must fit on a
supporter's top surface; ``footprint`` is the largest horizontal extent. Pure data and numpy: no
simulator is reachable from here (tests/test_layering.py).

Category i can carry category j directly on top when all of these hold (docs/relations.md):

1. i is rigid and its top surface is not ``none`` (flexible towels and sponges, knobbed lids
   carry nothing: the paper says flexible objects have no supporting property);
2. j is strictly smaller: footprint(j) < footprint(i), which makes S acyclic and one-directional;
3. j fits: base(j) <= top_size(i) (a flat top's usable edge, a recessed top's inner well);
   a ``rim`` top (cup, mug) carries only a lid whose base is within 80-105 % of the rim;
4. j's weight <= load_capacity(i).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np

from tamp.dag import longest_chain

TopSurface = Literal["flat", "recessed", "rim", "none"]
Shape = Literal["box", "disc", "bowl", "cup", "lid", "pot"]


@dataclass(frozen=True)
class Category:
    """One kind of object: geometry, mass and what it can carry on top."""

    name: str
    shape: Shape
    size: tuple[float, float, float]  # x, y, z extent [m]
    base: float  # contact size that must fit on a supporter's top [m]
    mass: float  # nominal mass [kg]
    rigid: bool  # flexible objects (towel, sponge) support nothing
    top_surface: TopSurface  # flat: anything that fits; recessed: nests inside; rim: lids only
    top_size: float  # usable top: flat edge, inner well diameter, or rim diameter [m]
    load_capacity: float  # heaviest object it carries directly on top [kg]
    friction: float = 0.5

    @property
    def footprint(self) -> float:
        """Largest horizontal extent [m]; strictly decreases up every support edge."""
        return max(self.size[0], self.size[1])

    @property
    def height(self) -> float:
        return self.size[2]


def _catalogue() -> MappingProxyType[str, Category]:
    entries = (
        Category("tray", "box", (0.45, 0.35, 0.03), 0.45, 0.60, True, "flat", 0.33, 6.0),
        Category("large_plate", "disc", (0.32, 0.32, 0.025), 0.32, 0.70, True, "recessed", 0.27, 4.0),
        Category("plate", "disc", (0.27, 0.27, 0.022), 0.27, 0.50, True, "recessed", 0.23, 3.0),
        Category("shallow_bowl", "bowl", (0.23, 0.23, 0.05), 0.23, 0.45, True, "recessed", 0.19, 2.5),
        Category("salad_plate", "disc", (0.21, 0.21, 0.02), 0.21, 0.35, True, "recessed", 0.16, 2.0),
        Category("pot", "pot", (0.24, 0.24, 0.14), 0.24, 1.40, True, "recessed", 0.22, 3.0),
        Category("box", "box", (0.20, 0.15, 0.08), 0.20, 0.40, True, "flat", 0.15, 2.0),
        Category("bowl", "bowl", (0.16, 0.16, 0.07), 0.16, 0.35, True, "recessed", 0.13, 1.5),
        Category("saucer", "disc", (0.15, 0.15, 0.02), 0.15, 0.15, True, "recessed", 0.10, 0.8),
        Category("small_bowl", "bowl", (0.11, 0.11, 0.05), 0.11, 0.15, True, "recessed", 0.09, 0.8),
        Category("mug", "cup", (0.12, 0.09, 0.10), 0.09, 0.30, True, "rim", 0.085, 0.3),
        Category("cup", "cup", (0.08, 0.08, 0.09), 0.08, 0.20, True, "rim", 0.075, 0.3),
        Category("lid", "lid", (0.078, 0.078, 0.02), 0.078, 0.06, True, "none", 0.0, 0.0),
        Category("towel", "box", (0.30, 0.20, 0.03), 0.30, 0.15, False, "none", 0.0, 0.0, 0.9),
        Category("sponge", "box", (0.10, 0.07, 0.03), 0.10, 0.03, False, "none", 0.0, 0.0, 0.9),
    )
    return MappingProxyType({c.name: c for c in entries})


CATALOGUE: MappingProxyType[str, Category] = _catalogue()
"""Read-only mapping from category name to :class:`Category`."""

SEMANTIC_CATEGORY_PAIRS: tuple[tuple[str, str], ...] = (
    ("cup", "lid"),
    ("mug", "lid"),
    ("saucer", "cup"),
)
"""(below, above) category pairs that belong together, e.g. a lid on its cup."""


def category(name: str) -> Category:
    """Look up a category; raises ``KeyError`` naming the known ones."""
    try:
        return CATALOGUE[name]
    except KeyError:
        known = ", ".join(sorted(CATALOGUE))
        raise KeyError(f"unknown category {name!r}; known categories: {known}") from None


RIM_FIT = (0.80, 1.05)


def category_supports(lower: Category, upper: Category, upper_weight: float | None = None) -> bool:
    """True when ``upper`` can rest directly on ``lower`` by the four rules above."""
    if not lower.rigid or lower.top_surface == "none":
        return False
    if not upper.footprint < lower.footprint:
        return False
    weight = upper.mass if upper_weight is None else upper_weight
    if weight > lower.load_capacity:
        return False
    if lower.top_surface == "rim":
        lo, hi = RIM_FIT
        return upper.shape == "lid" and lo * lower.top_size <= upper.base <= hi * lower.top_size
    return upper.base <= lower.top_size


def category_support_matrix(names: list[str]) -> np.ndarray:
    """Category-level S (nominal masses) for the named categories."""
    cats = [CATALOGUE[n] for n in names]
    return np.array([[int(a is not b and category_supports(a, b)) for b in cats] for a in cats], dtype=np.int64)


def max_catalogue_height() -> int:
    """Longest support chain the catalogue allows."""
    return longest_chain(category_support_matrix(sorted(CATALOGUE)))
