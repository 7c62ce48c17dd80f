"""Support edges the Franka Hand can actually build: no putting a low object deep into a pot.

The rule base says what can *rest* on what. Putting an object into a recessed supporter also
needs the hand: its fingers hold the object just below its top and reach ``FINGER_REACH`` below
the palm, and the palm (20 cm across) cannot go below the supporter's rim. So j can be placed in a
recessed i only when j's top, resting inside i, ends within ``FINGER_REACH - PALM_MARGIN`` of i's
rim. This drops, e.g., a salad plate, saucer or small bowl into a 14 cm pot (a cup or mug stays
allowed); every plate-in-plate and bowl-in-bowl edge stays. A stack must also stay together when
carried: a rectangular object in a round well whose diagonal is wider than the well's floor rests
on the sloping wall by its corners and slides off (a box on a pot slid 27.9 mm in a carry within
the friction limit, generated scene n9 H5 seed 8302), so those edges go too (:func:`sits_flat`:
no box on a plate or a pot, no sponge on a saucer). ``tamp run`` applies both; the paper's
abstract benchmarks (Tables I-III) use the rule base as is.
"""

from __future__ import annotations

import numpy as np

from robots.kinematics import FINGER_Z, TCP_Z
from scenes.objects import RestHeights
from tamp.catalogue import CATALOGUE
from tamp.grasps import CHORD_DEPTH, FINGERTIP_BELOW_TCP
from tamp.relations.model import Relations
from tamp.scene import Scene

FINGER_REACH = TCP_Z + FINGERTIP_BELOW_TCP - FINGER_Z  # fingertips below the palm (finger joints) [m]
PALM_MARGIN = 0.005  # m the palm keeps above a supporter's rim


def hand_can_place(lower: str, upper: str, rest: RestHeights) -> bool:
    """True unless ``upper`` would sit so deep inside a recessed ``lower`` that the palm hits its rim."""
    low, up = CATALOGUE[lower], CATALOGUE[upper]
    if low.top_surface != "recessed":
        return True
    palm = rest(lower, upper) + up.height - CHORD_DEPTH + FINGER_REACH
    return bool(palm - PALM_MARGIN >= low.height)


def sits_flat(lower: str, upper: str) -> bool:
    """False when a rectangular ``upper`` in a round recessed ``lower`` is too wide, by its diagonal,
    for the well's floor (``top_size``): it would rest on the sloping wall by its corners."""
    low, up = CATALOGUE[lower], CATALOGUE[upper]
    if low.top_surface != "recessed" or up.shape != "box":
        return True
    return bool(np.hypot(up.size[0], up.size[1]) <= low.top_size)


def restrict_to_hand(scene: Scene, relations: Relations) -> tuple[Relations, list[tuple[str, str]]]:
    """``relations`` without the support edges the hand cannot build, and those edges (lower, upper).

    Objects of categories outside the catalogue keep their edges (no geometry to judge them by).
    """
    s = relations.support_array().astype(np.int64)
    removed: list[tuple[str, str]] = []
    rest = RestHeights()
    try:
        for i, j in zip(*np.nonzero(s), strict=True):
            lo, up = scene.objects[i], scene.objects[j]
            if lo.category in CATALOGUE and up.category in CATALOGUE and not (
                    hand_can_place(lo.category, up.category, rest) and sits_flat(lo.category, up.category)):
                s[i, j] = 0
                removed.append((lo.id, up.id))
    finally:
        rest.close()
    if not removed:
        return relations, removed
    note = (f"hand reach: removed {len(removed)} support edge(s) the hand cannot build (too deep in a container) "
            "or that would rest on a well's sloping wall")
    return Relations.from_arrays(s, list(relations.semantic), relations.oracle, [*relations.notes, note]), removed
