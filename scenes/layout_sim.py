"""Real-size simulator layout: objects on a table without overlap, a cabinet L1 metres away, target slots.

The abstract paper scenes place points on a 6 x 6 unit square; the simulator needs every object's
real footprint on a real table. :func:`sim_layout` keeps a scene's objects (ids, categories,
weights), draws a yaw per object (uniform, or 0 with ``yaw="zero"``) and new positions in metres by
rejection sampling on a table whose length grows with the objects' total area, keeping ``gap``
between the turned footprint boxes (room for a finger) and ``edge_margin`` to the edge. The cabinet (a counter-height sideboard with a back panel) stands
parallel to the table, its centre line ``params.L1`` metres from the table's, and its top holds one
slot per object: a stack goes to the slot of its bottom object. Everything the world needs is in
``scene.layout`` (kind "sim").
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from scenes.footprints import Rect, boxes_clear, gap_box, turned_box_extent
from scenes.objects_geometry import body_spec
from tamp.catalogue import CATALOGUE
from tamp.errors import TampInputError
from tamp.generator import DEFAULT_CHAIN_FRACTION, generate_scene
from tamp.scene import Scene, SceneObject, SceneParams

TABLE_HEIGHT = 0.72  # m, a dining-table / counter top
TABLE_DEPTH = 0.80
TABLE_THICKNESS = 0.04
CABINET_HEIGHT = 0.72
CABINET_DEPTH = 0.60
CABINET_BACK_HEIGHT = 0.40
GAP = 0.05  # m between object footprints
EDGE_MARGIN = 0.03
FILL = 0.45  # footprint area / usable table area to start from
MIN_TABLE_LENGTH = 1.2
ROBOT_CLEARANCE = 0.05  # deck front to table edge at the start pose
DECK_HALF_LENGTH = 0.30
SAMPLE_TRIES = 400
YAW_MODES = ("random", "zero")
DEFAULT_YAW = "random"  # objects in real scenes stand at any yaw
YAW_STREAM = 0x9A3  # second entropy word of the yaw stream (positions use the seed alone)


def footprint_box(category: str) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of a category's footprint around its frame (yaw 0)."""
    lo, hi = body_spec(category).extents()
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _try_place(rng, boxes, yaws, length, depth, gap, margin):
    """Rejection-sample one position per footprint box (at its yaw) clear of the placed ones by ``gap``."""
    placed: list[tuple[float, float]] = []
    grown: list[Rect] = []
    for box, yaw in zip(boxes, yaws, strict=True):
        x0, y0, x1, y1 = turned_box_extent(box, yaw)
        lo = (-length / 2 + margin - x0, -depth / 2 + margin - y0)
        hi = (length / 2 - margin - x1, depth / 2 - margin - y1)
        if lo[0] > hi[0] or lo[1] > hi[1]:
            return None
        for _ in range(SAMPLE_TRIES):
            x, y = rng.uniform(lo, hi)
            r = gap_box(box, float(x), float(y), yaw, gap)
            if all(boxes_clear(r, s) for s in grown):
                placed.append((round(float(x), 4), round(float(y), 4)))
                grown.append(r)
                break
        else:
            return None
    return placed


def _pack_slots(items, length_budget, depth, gap, margin):
    """Shelf-pack footprints (largest first) into rows across ``depth``; returns positions and length."""
    rows: list[list[tuple[str, tuple[float, float, float, float]]]] = [[]]
    row_len = [0.0]
    for oid, box in items:
        w = box[2] - box[0] + gap
        if row_len[-1] + w > length_budget and rows[-1]:
            rows.append([])
            row_len.append(0.0)
        rows[-1].append((oid, box))
        row_len[-1] += w
    row_depths = [max(b[3] - b[1] for _, b in row) + gap for row in rows]
    if sum(row_depths) - gap + 2 * margin > depth:
        return None
    length = max(row_len) - gap + 2 * margin
    slots: dict[str, list[float]] = {}
    y_edge = -depth / 2 + margin
    for row, rd in zip(rows, row_depths, strict=True):
        x_edge = -length / 2 + margin
        for oid, (x0, y0, x1, _) in row:
            slots[oid] = [round(x_edge - x0, 4), round(y_edge - y0, 4)]
            x_edge += x1 - x0 + gap
        y_edge += rd
    return slots, length


def cabinet_slots(scene: Scene, depth: float = CABINET_DEPTH, gap: float = GAP, margin: float = EDGE_MARGIN):
    """One slot per object on the cabinet top (relative to the cabinet centre) and the cabinet length.

    Footprints are sorted deepest first and packed into rows (shelves); the shortest row length
    whose rows fit the cabinet's depth is found by bisection.
    """
    items = sorted(
        ((o.id, footprint_box(o.category)) for o in scene.objects),
        key=lambda it: (-(it[1][3] - it[1][1]), -(it[1][2] - it[1][0]), it[0]),
    )
    widths = [b[2] - b[0] + gap for _, b in items]
    lo, hi = max(widths), sum(widths) + 1e-6
    best = _pack_slots(items, hi, depth, gap, margin)
    if best is None:
        raise TampInputError(f"{scene.name}: an object is deeper than the {depth} m cabinet top")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        packed = _pack_slots(items, mid, depth, gap, margin)
        if packed is None:
            lo = mid
        else:
            best, hi = packed, mid
    return best


def draw_yaws(seed: int, count: int, mode: str) -> list[float]:
    """Object yaws: all 0 (``"zero"``) or uniform in [-pi, pi) from their own stream of ``seed`` (``"random"``).

    The yaws have their own random stream, so the positions drawn for yaw 0 are the ones the
    generator drew before it had yaws.
    """
    if mode not in YAW_MODES:
        raise ValueError(f"yaw mode {mode!r}: use one of {', '.join(YAW_MODES)}")
    if mode == "zero":
        return [0.0] * count
    rng = np.random.default_rng([seed, YAW_STREAM])
    return [round(float(v), 6) for v in rng.uniform(-np.pi, np.pi, size=count)]


def sim_layout(scene: Scene, seed: int, *, table_depth: float = TABLE_DEPTH, gap: float = GAP,
               yaw: str = DEFAULT_YAW) -> Scene:
    """The scene's objects re-placed in metres on a real-size table (yaws per ``yaw``), with table, cabinet and slots."""
    rng = np.random.default_rng(seed)
    yaws = draw_yaws(seed, scene.m, yaw)
    boxes = [footprint_box(o.category) for o in scene.objects]
    area = sum((b[2] - b[0] + gap) * (b[3] - b[1] + gap) for b in boxes)
    usable = table_depth - 2 * EDGE_MARGIN
    length = max(MIN_TABLE_LENGTH, area / (usable * FILL) + 2 * EDGE_MARGIN)
    # place big objects first: they are the hard ones to fit
    order = sorted(range(scene.m), key=lambda k: (-(boxes[k][2] - boxes[k][0]) * (boxes[k][3] - boxes[k][1]), k))
    for _ in range(60):
        placed = _try_place(rng, [boxes[k] for k in order], [yaws[k] for k in order], length, table_depth, gap,
                            EDGE_MARGIN)
        if placed is not None:
            break
        length *= 1.08
    else:  # pragma: no cover - the table grows until everything fits
        raise TampInputError(f"{scene.name}: could not place {scene.m} objects on a table up to {length:.1f} m long")
    positions: list[tuple[float, float]] = [(0.0, 0.0)] * scene.m
    for k, xy in zip(order, placed, strict=True):
        positions[k] = xy
    slots, cab_len = cabinet_slots(scene)
    l1 = scene.params.L1
    layout: dict[str, Any] = {
        "kind": "sim",
        "units": "m",
        "seed": seed,
        "gap": gap,
        "table": {"center": [0.0, 0.0], "size": [round(length, 4), table_depth], "height": TABLE_HEIGHT, "thickness": TABLE_THICKNESS},
        "cabinet": {"center": [0.0, l1], "size": [round(cab_len, 4), CABINET_DEPTH], "height": CABINET_HEIGHT, "back_height": CABINET_BACK_HEIGHT},
        "slots": {oid: [round(xy[0], 4), round(xy[1] + l1, 4)] for oid, xy in slots.items()},
        "robot_start": [0.0, round(-table_depth / 2 - ROBOT_CLEARANCE - DECK_HALF_LENGTH, 4), round(np.pi / 2, 6)],
    }
    objects = tuple(replace(o, position=positions[k], yaw=yaws[k]) for k, o in enumerate(scene.objects))
    return replace(scene, objects=objects, layout=layout)


def scene_from_categories(categories: list[str] | tuple[str, ...], seed: int = 0, name: str = "scene",
                          yaw: str = "zero") -> Scene:
    """A sim-layout scene with one object per listed category (ids '<category>_<k>', catalogue masses).

    Yaw 0 by default: the world tests build these scenes to test one thing at a known orientation.
    """
    counts: dict[str, int] = {}
    objects = []
    for cat in categories:
        k = counts.get(cat, 0)
        counts[cat] = k + 1
        objects.append(SceneObject(f"{cat}_{k}", cat, (0.0, 0.0), CATALOGUE[cat].mass))
    return sim_layout(Scene(name, SceneParams(), tuple(objects)), seed, yaw=yaw)


def generate_sim_scene(
    n_objects: int,
    max_height: int,
    seed: int,
    *,
    name: str | None = None,
    chain_fraction: float = DEFAULT_CHAIN_FRACTION,
    yaw: str = DEFAULT_YAW,
) -> Scene:
    """A generated scene (same categories and weights as ``generate_scene``) laid out for the simulator."""
    base = generate_scene(n_objects, max_height, seed, name=name or f"sim_n{n_objects}_h{max_height}_s{seed}",
                          chain_fraction=chain_fraction)
    return sim_layout(base, seed, yaw=yaw)
