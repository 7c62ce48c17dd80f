"""The static furniture of the simulator world: floor, table and target cabinet, from ``scene.layout``.

:func:`parse_sim_layout` checks the layout block of a ``tamp-scene/1`` file (kind "sim", written by
:mod:`scenes.layout_sim`) and says what to do when a scene is not a simulator scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from robots.bullet import pb
from tamp.checks import finite_number
from tamp.errors import TampInputError

LEG_SIZE = 0.05
CABINET_COLOR = (0.55, 0.42, 0.3, 1.0)
TABLE_COLOR = (0.72, 0.6, 0.45, 1.0)


@dataclass(frozen=True)
class Furniture:
    """A box-shaped top: centre (x, y), size (x, y), top height, slab thickness."""

    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    thickness: float

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (
            abs(x - self.center[0]) <= self.size[0] / 2 - margin
            and abs(y - self.center[1]) <= self.size[1] / 2 - margin
        )


@dataclass(frozen=True)
class SimLayout:
    table: Furniture
    cabinet: Furniture
    back_height: float
    slots: dict[str, tuple[float, float]]
    robot_start: tuple[float, float, float]


def _pair(raw: Any, where: str, positive: bool = False) -> tuple[float, float]:
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        raise TampInputError(f"layout.{where}: expected [x, y] numbers, got {ascii(raw)[:80]}")
    return (finite_number(raw[0], f"layout.{where}[0]", positive=positive),
            finite_number(raw[1], f"layout.{where}[1]", positive=positive))


def _number(raw: Any, where: str, positive: bool = True) -> float:
    return finite_number(raw, f"layout.{where}", positive=positive)


def parse_sim_layout(layout: dict[str, Any], ids: tuple[str, ...], source: str = "scene") -> SimLayout:
    """Validated simulator layout; TampInputError names the field and the fix."""
    kind = layout.get("kind")
    if kind != "sim":
        raise TampInputError(
            f"{source}: layout kind is {kind!r}, not 'sim': its positions are abstract table units, "
            "not metres on a real table; make a simulator scene with `tamp scene generate ... --layout sim`"
        )
    try:
        t, c = layout["table"], layout["cabinet"]
        table = Furniture(_pair(t["center"], "table.center"), _pair(t["size"], "table.size", positive=True),
                          _number(t["height"], "table.height"), _number(t.get("thickness", 0.04), "table.thickness"))
        cabinet = Furniture(_pair(c["center"], "cabinet.center"), _pair(c["size"], "cabinet.size", positive=True),
                            _number(c["height"], "cabinet.height"), 0.0)
        slots_raw = layout["slots"]
        start = layout.get("robot_start", [0.0, -1.0, 1.5708])
    except KeyError as exc:
        raise TampInputError(f"{source}: layout is missing {exc.args[0]!r}; regenerate it with --layout sim") from None
    except TypeError:  # "table" or "cabinet" is not an object
        raise TampInputError(f"{source}: layout.table and layout.cabinet must be objects; regenerate it with --layout sim") from None
    except TampInputError as exc:
        raise TampInputError(f"{source}: {exc}") from None
    if table.thickness >= table.height:
        raise TampInputError(f"{source}: layout.table.thickness {table.thickness} must be below its height {table.height}")
    if not isinstance(slots_raw, dict):
        raise TampInputError(f"{source}: layout.slots must map object ids to [x, y]")
    missing = [i for i in ids if i not in slots_raw]
    if missing:
        raise TampInputError(f"{source}: layout.slots has no slot for {missing[0]!r}; regenerate the layout")
    if not isinstance(start, (list, tuple)) or len(start) != 3:
        raise TampInputError(f"{source}: layout.robot_start must be [x, y, yaw]")
    try:
        slots = {i: _pair(slots_raw[i], f"slots.{i}") for i in ids}
        robot_start = tuple(finite_number(v, f"layout.robot_start[{k}]") for k, v in enumerate(start))
        back_height = _number(c.get("back_height", 0.4), "cabinet.back_height", positive=False)
    except TampInputError as exc:
        raise TampInputError(f"{source}: {exc}") from None
    if back_height < 0:
        raise TampInputError(f"{source}: layout.cabinet.back_height: must be >= 0, got {back_height}")
    return SimLayout(table, cabinet, back_height, slots, robot_start)


def _static_body(client: int, boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]], color) -> int:
    """One mass-0 body made of boxes given as (half extents, centre)."""
    halves = [list(h) for h, _ in boxes]
    centres = [list(c) for _, c in boxes]
    n = len(boxes)
    col = pb.createCollisionShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=centres,
                                       physicsClientId=client)
    vis = pb.createVisualShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=centres,
                                    rgbaColors=[list(color)] * n, physicsClientId=client)
    return pb.createMultiBody(0.0, col, vis, basePosition=[0, 0, 0], physicsClientId=client)


def build_floor(client: int) -> int:
    col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[30, 30, 0.001], rgbaColor=[0.82, 0.82, 0.8, 1],
                               visualFramePosition=[0, 0, -0.001], physicsClientId=client)
    return pb.createMultiBody(0.0, col, vis, physicsClientId=client)


def build_table(client: int, table: Furniture) -> int:
    (cx, cy), (sx, sy), h, th = table.center, table.size, table.height, table.thickness
    boxes = [((sx / 2, sy / 2, th / 2), (cx, cy, h - th / 2))]
    leg_h = (h - th) / 2
    for ex in (-1, 1):
        for ey in (-1, 1):
            boxes.append(((LEG_SIZE / 2, LEG_SIZE / 2, leg_h),
                          (cx + ex * (sx / 2 - 0.06), cy + ey * (sy / 2 - 0.06), leg_h)))
    return _static_body(client, boxes, TABLE_COLOR)


def build_cabinet(client: int, cabinet: Furniture, back_height: float) -> int:
    """A sideboard: a solid body up to the top height and a back panel on the far (+y) side."""
    (cx, cy), (sx, sy), h = cabinet.center, cabinet.size, cabinet.height
    panel = 0.02
    boxes = [
        ((sx / 2, sy / 2, h / 2), (cx, cy, h / 2)),
        ((sx / 2, panel / 2, back_height / 2), (cx, cy + sy / 2 + panel / 2, h + back_height / 2)),
    ]
    return _static_body(client, boxes, CABINET_COLOR)


def build_slot_markers(client: int, cabinet: Furniture, slots: dict[str, tuple[float, float]], footprints) -> list[int]:
    """Visual-only outlines of the target slots on the cabinet top (no collision shapes)."""
    bodies = []
    for oid, (x, y) in slots.items():
        x0, y0, x1, y1 = footprints(oid)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[(x1 - x0) / 2, (y1 - y0) / 2, 0.0005],
                                   rgbaColor=[0.93, 0.9, 0.8, 1], physicsClientId=client)
        centre = [x + (x0 + x1) / 2, y + (y0 + y1) / 2, cabinet.height + 0.0005]
        bodies.append(pb.createMultiBody(0.0, -1, vis, basePosition=centre, physicsClientId=client))
    return bodies
