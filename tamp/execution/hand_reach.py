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
no box on a plate or a pot, no sponge on a saucer). And the whole hand must fit into the well
where the palm rule lets it go below the rim (:func:`hand_fits_well`: the Franka Hand's
collision vertices at some grasp, holding and released, inside the supporter's sloping wall):
this drops a lid, a small bowl or a sponge into the 7 cm deep bowl, which the skills never
built at any base pose, grasp or yaw (the coverage sweep's only failing edges), while every edge
they do build keeps at least 10 mm (a plate in a large plate). ``tamp run`` applies all three;
the paper's abstract benchmarks (Tables I-III) use the rule base as is.
"""

from __future__ import annotations

import numpy as np

from robots.hand_hull import HandHull
from robots.kinematics import FINGER_Z, TCP_Z
from scenes.objects import RestHeights
from scenes.objects_geometry import body_spec, well_inner_radius
from tamp.catalogue import CATALOGUE
from tamp.grasps import CHORD_DEPTH, FINGERTIP_BELOW_TCP, RELEASE_MIN_OPENING, grasps_for
from tamp.relations.model import Relations
from tamp.scene import Scene

FINGER_REACH = TCP_Z + FINGERTIP_BELOW_TCP - FINGER_Z  # fingertips below the palm (finger joints) [m]
PALM_MARGIN = 0.005  # m the palm keeps above a supporter's rim
WELL_MARGIN = 0.005  # m the hand keeps from a well's inner wall, as the palm above a rim (the edges the
# skills never built leave at most 0.6 mm, the closest they build 9.7 mm)


def hand_can_place(lower: str, upper: str, rest: RestHeights) -> bool:
    """True unless ``upper`` would sit so deep inside a recessed ``lower`` that the palm hits its rim."""
    low, up = CATALOGUE[lower], CATALOGUE[upper]
    if low.top_surface != "recessed":
        return True
    palm = rest(lower, upper) + up.height - CHORD_DEPTH + FINGER_REACH
    return bool(palm - PALM_MARGIN >= low.height)


def well_clearance(lower: str, upper: str, rest: RestHeights, hull: HandHull) -> float:
    """The most room [m] any grasp of ``upper``, resting in a recessed ``lower``, leaves between
    the hand and the well's inner wall (negative: every grasp puts the hand into the wall).

    Every collision vertex of the hand below the rim, with the fingers closed on the object (the
    place) and opened as far as a release always opens (``RELEASE_MIN_OPENING`` past the holding
    width, at most the grasp's opening), must lie inside the conical wall's inner face at its
    height; vertices above the rim are free (a hull edge crossing the rim is not clipped: no kept
    edge of the catalogue has one near the wall's top). ``inf`` when some grasp keeps the whole hand above.
    """
    f = body_spec(lower).features
    height = f["height"]
    lift = np.array([0.0, 0.0, rest(lower, upper)])  # the upper object's frame in the lower's
    best = -np.inf
    for grasp in grasps_for(upper):
        room = np.inf
        for width in (grasp.hold_width, min(grasp.width, grasp.hold_width + RELEASE_MIN_OPENING)):
            hand = hull.points(width) + np.array([0.0, 0.0, -TCP_Z])  # in the TCP frame
            pts = hand @ grasp.tcp_in_object[:3, :3].T + grasp.tcp_in_object[:3, 3] + lift
            low = pts[:, 2] < height
            if low.any():
                inner = well_inner_radius(f, pts[low, 2])
                room = min(room, float((inner - np.hypot(pts[low, 0], pts[low, 1])).min()))
        best = max(best, room)
    return float(best)


def hand_fits_well(lower: str, upper: str, rest: RestHeights, hull: HandHull) -> bool:
    """True unless every grasp of ``upper`` put into a recessed ``lower`` brings the hand within
    ``WELL_MARGIN`` of the well's wall (or through it)."""
    if CATALOGUE[lower].top_surface != "recessed":
        return True
    return well_clearance(lower, upper, rest, hull) >= WELL_MARGIN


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
    hull = HandHull.load()
    buildable: dict[tuple[str, str], bool] = {}
    try:
        for i, j in zip(*np.nonzero(s), strict=True):
            lo, up = scene.objects[i].category, scene.objects[j].category
            if lo not in CATALOGUE or up not in CATALOGUE:
                continue
            if (lo, up) not in buildable:
                buildable[lo, up] = (hand_can_place(lo, up, rest) and sits_flat(lo, up)
                                     and hand_fits_well(lo, up, rest, hull))
            if not buildable[lo, up]:
                s[i, j] = 0
                removed.append((scene.objects[i].id, scene.objects[j].id))
    finally:
        rest.close()
    if not removed:
        return relations, removed
    note = (f"hand reach: removed {len(removed)} support edge(s) the hand cannot build (too deep in a container, "
            "or no room for the hand in a well) or that would rest on a well's sloping wall")
    return Relations.from_arrays(s, list(relations.semantic), relations.oracle, [*relations.notes, note]), removed
