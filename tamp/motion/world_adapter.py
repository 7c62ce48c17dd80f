"""The one collision checker (:class:`tamp.motion.collision.CollisionChecker`) on the simulator world.

- :func:`world_checker`: ``is_valid(q)`` for the arm or the base of a ``scenes.world.World``'s
  robot, with the world's self-collision pairs and what it holds (broadphase or pairwise; supports
  a positive clearance and allowed pairs);
- :func:`collisions` / :func:`is_collision_free`: the colliding pairs by name (``robot:<link>``,
  an object id, 'table', 'cabinet', 'floor') in a given robot configuration, with names or name
  pairs to ignore; the same checker underneath.
The checker switches the world's collision-filter mode as the world does ('query' for one
broadphase pass, 'physics' for per-pair queries); held bodies follow the TCP with their current
offsets. ``python -m tamp.motion.world_adapter`` times physics and both collision methods.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from robots.bullet import pb
from tamp.motion.collision import (
    BROADPHASE,
    PAIRWISE,
    Attachment,
    CollisionChecker,
    Hit,
    attachment_offset,
)

WORLD_TOLERANCE = 1e-4  # m of penetration before a contact counts as a collision
ROBOT = "robot"


@dataclass(frozen=True)
class Contact:
    """A colliding pair (names sorted: a < b): ``robot:<link>``, an object id, 'table', 'cabinet', 'floor'."""

    a: str
    b: str
    distance: float

    @classmethod
    def of(cls, a: str, b: str, distance: float) -> Contact:
        return cls(a, b, distance) if a <= b else cls(b, a, distance)


def held_attachments(world) -> list[Attachment]:
    """The grasped object and its riders as attachments to the TCP link (empty when nothing is held)."""
    if world.grasp is None:
        return []
    robot = world.robot
    touching = frozenset({robot.hand_link, *robot.finger_links})
    out = []
    for oid in world.grasp.held:
        body = world.objects[oid].body
        out.append(Attachment(body, robot.tcp_link, attachment_offset(world.client, robot.body, robot.tcp_link, body), touching))
    return out


def world_checker(
    world,
    group: str = "arm",
    clearance: float = -WORLD_TOLERANCE,
    method: str = BROADPHASE,
    allowed: Iterable[tuple[str, str]] = (),
    held_clearance: float = 0.0,
) -> CollisionChecker:
    """A checker moving the arm (``group='arm'``), the base (``'base'``) or both (``'body'``: the
    base's x, y, yaw then the 7 arm joints, for an arm motion during a drive) of ``world``'s robot.

    ``allowed``: pairs of names whose contacts are ignored, each 'robot', an object id, 'table',
    'cabinet' or 'floor' (e.g. ('plate_0', 'table') while lifting plate_0 off the table).
    ``held_clearance``: the gap (m) held objects must keep to every other object; one already
    closer now may not get closer (a carried stack must not graze what it passes over).
    """
    if group not in ("arm", "base", "body"):
        raise ValueError(f"group {group!r}: use 'arm', 'base' or 'body'")
    robot = world.robot
    joints = {"arm": robot.arm_joints, "base": robot.base_joints, "body": robot.base_joints + robot.arm_joints}[group]
    bodies = dict(world.bodies)
    bodies["robot"] = robot.body
    pairs = []
    for a, b in allowed:
        if a not in bodies or b not in bodies:
            raise KeyError(f"allowed pair ({a!r}, {b!r}): names must be 'robot' or one of {sorted(bodies)}")
        pairs.append((bodies[a], bodies[b]))
    n = pb.getNumBodies(physicsClientId=world.client)
    obstacles = [pb.getBodyUniqueId(i, physicsClientId=world.client) for i in range(n)]
    held_now = world.held

    def use_world_masks(m: str) -> None:
        held = world.held
        if held != held_now:
            raise RuntimeError(
                f"the world now holds {list(held)}, this checker was made holding {list(held_now)}: "
                "make a new world_checker after attach/detach"
            )
        world.collision_mode("query" if m == BROADPHASE else "physics")

    others = [o.body for oid, o in world.objects.items() if oid not in held_now]
    checker = CollisionChecker(world.client, robot.body, joints, obstacles, world.self_collision_pairs,
                               held_attachments(world), clearance, method, pairs, use_world_masks,
                               held_clearance, others if held_now else ())
    if held_now and held_clearance > 0.0:
        use_world_masks(method)
        checker.gap_start = checker.held_gaps()
    return checker


def _name(world, body: int, link: int) -> str:
    if body == world.robot.body:
        return f"{ROBOT}:{world.robot.link_name[link]}"
    return world.body_names[body]


def _ignore_sets(ignore: Iterable) -> tuple[set[str], set[frozenset[str]]]:
    """(names, name pairs) to leave out: a string ignores every contact of that name."""
    names, pairs = set(), set()
    for item in ignore:
        if isinstance(item, str):
            names.add(item)
        else:
            pairs.add(frozenset(item))
    return names, pairs


def collisions(
    world, *, base=None, arm=None, gripper: float | None = None, ignore: Iterable = (),
    tolerance: float = WORLD_TOLERANCE, first: bool = False, method: str = BROADPHASE,
) -> list[Contact]:
    """Colliding pairs in the given robot configuration (None keeps the current one).

    ``ignore`` holds names or (name, name) pairs to leave out, e.g. ``[("plate_0", "table")]``
    while lifting plate_0 off the table. With ``first`` the search stops at the first hit;
    ``method`` is the checker's (broadphase, or pairwise for cross-checking).
    """
    if base is not None or arm is not None or gripper is not None:
        world.set_robot(base=base, arm=arm, gripper=gripper)
    names, pairs = _ignore_sets(ignore)

    def named(hit: Hit) -> tuple[str, str]:
        return _name(world, hit[0], hit[1]), _name(world, hit[2], hit[3])

    def keep(hit: Hit) -> bool:
        na, nb = named(hit)
        return na not in names and nb not in names and frozenset((na, nb)) not in pairs

    hits = world_checker(world, clearance=-tolerance, method=method).contacts(first=first, keep=keep)
    return [Contact.of(*named(h), float(h[4])) for h in hits]


def is_collision_free(world, *, base=None, arm=None, gripper: float | None = None,
                      ignore: Iterable = (), tolerance: float = WORLD_TOLERANCE) -> bool:
    """True when :func:`collisions` finds nothing (stops at the first hit)."""
    return not collisions(world, base=base, arm=arm, gripper=gripper, ignore=ignore, tolerance=tolerance, first=True)


def main() -> None:
    """Print physics and collision-check speed on a generated 15-object scene (docs/world.md)."""
    import time

    import numpy as np

    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    with World(generate_sim_scene(15, 6, 0)) as world:
        world.step(100)
        t = time.perf_counter()
        world.step(1000)
        print(f"physics: {1000 / (time.perf_counter() - t):.0f} steps/s (15 objects + robot, "
              f"{1 / world.time_step:.0f} Hz, 100 iterations)")
        rng = np.random.default_rng(0)
        lim = world.config.arm
        qs = [rng.uniform(lim.position_min, lim.position_max) for _ in range(500)]
        answers, seconds = {}, {}
        for method in (BROADPHASE, PAIRWISE):
            t = time.perf_counter()
            answers[method] = [{(c.a, c.b) for c in collisions(world, arm=q, method=method)} for q in qs]
            seconds[method] = (time.perf_counter() - t) / len(qs)
        agree = sum(x == y for x, y in zip(answers[BROADPHASE], answers[PAIRWISE], strict=True))
        print(f"collision query: {seconds[BROADPHASE] * 1e6:.0f} us/state one pass, "
              f"{seconds[PAIRWISE] * 1e6:.0f} us/state per pair, agreeing on {agree}/{len(qs)} random arm states")

if __name__ == "__main__":
    main()
