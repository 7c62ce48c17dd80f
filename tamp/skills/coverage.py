"""Grasp and place coverage of the skills: which (category, table position, yaw) the pick skill
can pick and then put in its cabinet slot, and which allowed stack edges it can build.

Planning only (no physics): a case succeeds when :func:`tamp.skills.pick` returns a Command whose
look-ahead (the place in the slot, or on the lower object) is feasible too. Positions: a grid over
the table top with the footprint inside the edge margin (edges and corners included); yaws: 8.
``scripts/coverage_sweep.py`` runs the whole sweep; tests/skills run a fast subset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Case:
    """One coverage case and its outcome (``reason`` empty on success)."""

    kind: str  # "alone" or "edge"
    category: str  # the picked category
    support: str  # "cabinet" or the lower category
    x: float
    y: float
    yaw: float
    ok: bool
    reason: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "category": self.category, "support": self.support, "x": self.x, "y": self.y,
                "yaw": self.yaw, "ok": self.ok, "reason": self.reason}


def _world(categories: list[str], name: str):
    from scenes.layout_sim import scene_from_categories
    from scenes.world import World

    return World(scene_from_categories(categories, 0, name))


def table_grid(world, category: str, nx: int, ny: int, margin: float = 0.03) -> list[tuple[float, float]]:
    """Positions on the table where ``category``'s footprint circle stays ``margin`` inside the edge."""
    from scenes.layout_sim import footprint_box

    x0, y0, x1, y1 = footprint_box(category)
    r = float(np.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1))))  # any yaw fits
    t = world.layout.table
    xs = np.linspace(t.center[0] - t.size[0] / 2 + margin + r, t.center[0] + t.size[0] / 2 - margin - r, nx)
    ys = np.linspace(t.center[1] - t.size[1] / 2 + margin + r, t.center[1] + t.size[1] / 2 - margin - r, ny)
    return [(float(x), float(y)) for x in xs for y in ys]


def _slot_check(world, mp, oid: str):
    from tamp.execution.actions import ActionExecutor
    from tamp.execution.motion_steps import StepRunner

    ex = ActionExecutor(world, mp, StepRunner(world))
    return lambda: ex.place_in_slot(oid, world.layout.slots[oid])


def sweep_alone(category: str, nx: int = 5, ny: int = 3, yaws: int = 8, progress=None) -> list[Case]:
    """``category`` alone on the table at a grid of positions x ``yaws`` yaws: pick, then its slot."""
    from tamp.grasps import place_on_surface
    from tamp.skills import MotionPlanner, pick

    out = []
    world = _world([category], f"coverage_{category}")
    try:
        oid = f"{category}_0"
        mp = MotionPlanner(world)
        start = world.snapshot()
        z = world.layout.table.height
        for x, y in table_grid(world, category, nx, ny):
            for k in range(yaws):
                yaw = 2 * np.pi * k / yaws
                world.restore(start)
                world.set_object_pose(oid, place_on_surface(x, y, z, yaw, clearance=0.0))
                cmd = pick(world, mp, oid, then=_slot_check(world, mp, oid))
                out.append(Case("alone", category, "cabinet", x, y, yaw, bool(cmd), "" if cmd else cmd.message()))
                if progress is not None:
                    progress()
    finally:
        world.close()
    return out


def sweep_edge(lower: str, upper: str, yaws: int = 2, progress=None) -> list[Case]:
    """``upper`` picked and put on ``lower`` (both on the table, ``lower`` at ``yaws`` yaws)."""
    from tamp.execution.actions import ActionExecutor
    from tamp.execution.motion_steps import StepRunner
    from tamp.grasps import place_on_surface
    from tamp.skills import MotionPlanner, pick

    out = []
    world = _world([lower, upper], f"coverage_{lower}_{upper}")
    try:
        lo, up = f"{lower}_0", f"{upper}_0"
        mp = MotionPlanner(world)
        ex = ActionExecutor(world, mp, StepRunner(world))
        start = world.snapshot()
        pose = world.object_pose(lo)
        for k in range(yaws):
            yaw = np.pi / 4 * k
            world.restore(start)
            world.set_object_pose(lo, place_on_surface(pose[0, 3], pose[1, 3], pose[2, 3], yaw, clearance=0.0))
            cmd = pick(world, mp, up, then=lambda: ex.place_on(up, lo))
            out.append(Case("edge", upper, lower, float(pose[0, 3]), float(pose[1, 3]), yaw, bool(cmd),
                            "" if cmd else cmd.message()))
            if progress is not None:
                progress()
    finally:
        world.close()
    return out


def allowed_edges() -> list[tuple[str, str]]:
    """Every (lower, upper) category pair the rules allow and the hand can build."""
    from scenes.layout_sim import scene_from_categories
    from tamp.catalogue import CATALOGUE
    from tamp.execution.hand_reach import restrict_to_hand
    from tamp.relations import get_relations

    cats = sorted(CATALOGUE)
    scene = scene_from_categories(cats, 0, "edges")
    rel, _ = restrict_to_hand(scene, get_relations(scene))
    s = rel.support_array()
    return [(scene.objects[i].category, scene.objects[j].category) for i, j in zip(*np.nonzero(s), strict=True)]


def summary(cases: list[Case]) -> dict:
    """Success counts per kind and category, and the failures."""
    out: dict = {"cases": len(cases), "ok": sum(c.ok for c in cases)}
    out["rate"] = out["ok"] / len(cases) if cases else None
    per: dict = {}
    for c in cases:
        key = f"{c.kind}:{c.category}" + ("" if c.kind == "alone" else f"_on_{c.support}")
        d = per.setdefault(key, {"cases": 0, "ok": 0})
        d["cases"] += 1
        d["ok"] += c.ok
    out["per"] = per
    out["failures"] = [c.to_dict() for c in cases if not c.ok]
    return out


__all__ = ["Case", "allowed_edges", "summary", "sweep_alone", "sweep_edge", "table_grid"]
