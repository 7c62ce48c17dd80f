"""Regression features of a plan: the paper form's run totals and the richer form's per-action terms.

Paper form (tamp.time_model, table form): T = C1 * N + D / v1 + (2K - 1) * L1 / v2, linear in
(C1, 1/v1, L1/v2) with features (N objects, D reach length, 2K - 1 drives). Richer form: each
action kind has its own linear model of the terms the executor pays (RICH_TERMS): a constant per
stack op / stack grasp / transport / place / return, the reach of a stack op (from the object
it moves to where the stack is built: its bottom object's position, task_plan), the grasped or
placed stack's extra objects, the base's walk at the table to the first object of the first
stack (from where the robot arrives at the table, the layout's robot_start), the base drive
length table <-> cabinet slot, and the carrying penalty (drive length when a multi-object,
friction-held stack is carried). The drive back from the cabinet ends where the next stack's
first pick stands (the executor plans that pick from the cabinet), so a return is priced to the
next stack's first object and that stack's first pick walks no further.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tamp.scene import Scene

PAPER_TERMS: tuple[str, ...] = ("C1", "inv_v1", "drive_s")
RICH_TERMS: dict[str, tuple[str, ...]] = {
    "stack": ("per_op_s", "per_reach_m_s", "per_walk_m_s"),
    "grasp_stack": ("per_grasp_s", "per_extra_object_s", "per_walk_m_s"),
    "transport": ("per_drive_s", "per_drive_m_s", "carry_stack_per_m_s"),
    "place": ("per_place_s", "per_extra_object_s"),
    "return": ("per_drive_s", "per_drive_m_s"),
}


def paper_features(scene: Scene, groups: Sequence[Sequence[str]]) -> np.ndarray:
    """[N, D, 2K - 1] of a plan given as object ids per stack, bottom to top."""
    pos = scene.positions()
    index = scene.index_of()
    reach = sum(float(np.linalg.norm(pos[index[a]] - pos[index[b]])) for g in groups for b, a in zip(g, g[1:], strict=False))
    k = len(groups)
    return np.array([sum(len(g) for g in groups), reach, max(0, 2 * k - 1)], dtype=float)


def _slot(scene: Scene, object_id: str) -> np.ndarray:
    slots = (scene.layout or {}).get("slots", {})
    if object_id in slots:
        return np.asarray(slots[object_id], dtype=float)
    return np.array([0.0, scene.params.L1])  # abstract layout: the cabinet L1 away, on the table's axis


def _arrival(scene: Scene) -> np.ndarray:
    """Where the robot comes to the table (the sim layout's robot_start; the origin otherwise)."""
    start = (scene.layout or {}).get("robot_start")
    return np.asarray(start[:2], dtype=float) if start else np.zeros(2)


def _first_pick(group: Sequence[str]) -> str:
    """The object a stack's first pick takes: the one stacked first, or the bottom of a single."""
    return group[1] if len(group) > 1 else group[0]


def action_features(scene: Scene, groups: Sequence[Sequence[str]], kind: str, group: int,
                    objects: Sequence[str], target: str) -> np.ndarray:
    """The richer form's terms (RICH_TERMS[kind]) of one action of the plan ``groups``."""
    pos = scene.positions()
    index = scene.index_of()
    if kind == "stack":
        above = pos[index[objects[0]]]
        reach = float(np.linalg.norm(above - pos[index[groups[group][0]]]))
        walk = float(np.linalg.norm(above - _arrival(scene))) if group == 0 and objects[0] == groups[0][1] else 0.0
        return np.array([1.0, reach, walk])
    if kind == "grasp_stack":
        walk = float(np.linalg.norm(pos[index[objects[0]]] - _arrival(scene))) if group == 0 and len(objects) == 1 else 0.0
        return np.array([1.0, float(len(objects) - 1), walk])
    if kind == "place":
        return np.array([1.0, float(len(objects) - 1)])
    if kind == "transport":
        bottom = objects[0]
        dist = float(np.linalg.norm(_slot(scene, bottom) - pos[index[bottom]]))
        return np.array([1.0, dist, dist if len(objects) > 1 else 0.0])
    if kind == "return":
        here = _slot(scene, groups[group][0])
        nxt = _first_pick(groups[group + 1]) if group + 1 < len(groups) else groups[group][0]
        return np.array([1.0, float(np.linalg.norm(pos[index[nxt]] - here))])
    raise ValueError(f"unknown action kind {kind!r}")
