"""What a simulator scene must satisfy before a world is built from it (``tamp scene validate``, ``view``, ``run``).

A ``tamp-scene/1`` file may use categories outside the catalogue when it brings its own support
matrix; the symbolic commands accept it, but the simulator has geometry only for the catalogue's
categories. :func:`validate_sim_scene` checks, in order: the layout block (finite values, positive
sizes, every slot centre on the cabinet top, the robot's start clear of the furniture), that every
category has simulator geometry, and that
every object's footprint lies on the table and overlaps no other footprint
(:mod:`scenes.footprints`, at the objects' yaws).
"""

from __future__ import annotations

from robots.kinematics import DECK_SIZE
from scenes.footprints import Rect, boxes_clear, extent, footprint_parts, footprints_overlap, placed
from scenes.world_static import Furniture, SimLayout, parse_sim_layout
from tamp.catalogue import CATALOGUE
from tamp.errors import TampInputError
from tamp.scene import Scene


def check_geometry(scene: Scene, source: str = "scene") -> None:
    """Every object's category must be one the simulator can build (the catalogue's)."""
    missing = sorted({o.category for o in scene.objects if o.category not in CATALOGUE})
    if missing:
        first = next(k for k, o in enumerate(scene.objects) if o.category in missing)
        raise TampInputError(
            f"{source}: {'category' if len(missing) == 1 else 'categories'} {', '.join(repr(c) for c in missing)} "
            f"{'has' if len(missing) == 1 else 'have'} no simulator geometry "
            f"(first: objects[{first}] ({scene.objects[first].id})); the simulator builds only "
            f"{', '.join(sorted(CATALOGUE))}: use those for a sim-layout scene"
        )


def check_footprints(scene: Scene, table: Furniture, source: str = "scene") -> None:
    """Objects must lie on the table and their footprints, turned by their yaws, must not overlap."""
    done = []
    x_lo, x_hi = table.center[0] - table.size[0] / 2, table.center[0] + table.size[0] / 2
    y_lo, y_hi = table.center[1] - table.size[1] / 2, table.center[1] + table.size[1] / 2
    for k, o in enumerate(scene.objects):
        shapes = placed(footprint_parts(o.category), o.position[0], o.position[1], o.yaw)
        x0, y0, x1, y1 = extent(shapes)
        tol = 1e-9
        if x0 < x_lo - tol or x1 > x_hi + tol or y0 < y_lo - tol or y1 > y_hi + tol:
            raise TampInputError(
                f"{source}: objects[{k}] ({o.id}) at {list(o.position)} m does not lie on the table "
                f"(centre {list(table.center)}, size {list(table.size)}); move it or regenerate with --layout sim"
            )
        for j, other in done:
            if footprints_overlap(shapes, other):
                raise TampInputError(
                    f"{source}: objects[{k}] ({o.id}) overlaps objects[{j}] ({scene.objects[j].id}) on the table; "
                    "move one of them or regenerate with --layout sim"
                )
        done.append((k, shapes))


def check_slots(layout: SimLayout, source: str = "scene") -> None:
    """Every slot centre must lie on the cabinet top."""
    cab = layout.cabinet
    for oid, (x, y) in sorted(layout.slots.items()):
        if not cab.contains(x, y):
            raise TampInputError(f"{source}: layout.slots.{oid} = [{x}, {y}] is not on the cabinet top "
                                 f"(centre {list(cab.center)}, size {list(cab.size)}); regenerate the layout")


def check_robot_start(layout: SimLayout, source: str = "scene") -> None:
    """The robot's deck at ``robot_start`` must stand clear of the table and the cabinet (a start
    inside the table left every plan to fight its way out: a 6 s run ground on for minutes)."""
    x, y, yaw = layout.robot_start
    deck = Rect(x, y, DECK_SIZE[0] / 2, DECK_SIZE[1] / 2, yaw)
    for name, top in (("table", layout.table), ("cabinet", layout.cabinet)):
        if not boxes_clear(deck, Rect(top.center[0], top.center[1], top.size[0] / 2, top.size[1] / 2)):
            raise TampInputError(f"{source}: layout.robot_start {[x, y, yaw]} puts the robot's deck "
                                 f"({DECK_SIZE[0]:.2f} x {DECK_SIZE[1]:.2f} m) into the {name}; move it clear "
                                 "(a generated start stands 5 cm in front of the table)")


def validate_sim_scene(scene: Scene, source: str = "scene") -> SimLayout:
    """The parsed layout of a simulator scene that passes every check above (else TampInputError)."""
    layout = parse_sim_layout(scene.layout, scene.ids, source)
    check_slots(layout, source)
    check_robot_start(layout, source)
    check_geometry(scene, source)
    check_footprints(scene, layout.table, source)
    return layout
