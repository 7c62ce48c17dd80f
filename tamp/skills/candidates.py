"""The candidates skills backtrack over: standing poses, grasps, place yaws (deterministic order).

Base poses: the current one first, then the world's standing poses near the target
(:meth:`scenes.world.World.base_poses_near`: all four sides of the table), those on the robot's
current side of the table first so a reachable object does not send the robot around the table.
For a stack op (a pick followed by a place on the table), :func:`shared_bases` orders them by the
driving they cost, preferring a pose from which both the pick and the place are within reach.
"""

from __future__ import annotations

import numpy as np

from robots.kinematics import shoulder_distance, wrap_angle

REACH = 0.8  # m from the arm's mount to a point on the table within which a pick or place is tried without driving
LIMIT_MARGIN = 0.01  # rad: grasp configurations keep this far inside the joint limits (every IK solution keeps
# tamp.motion.world_kinematics.IK_LIMIT_MARGIN; a grasp more, as physics can push it further)
LIFT = 0.10  # m: straight up after grasping and above a place pose before descending


def lifted(pose: np.ndarray, dz: float) -> np.ndarray:
    """``pose`` moved ``dz`` up (world z)."""
    out = np.array(pose, dtype=float)
    out[2, 3] += dz
    return out


def same_base(a: np.ndarray, b: np.ndarray) -> bool:
    d = np.asarray(a, float) - np.asarray(b, float)
    d[2] = wrap_angle(d[2])
    return bool(np.abs(d).max() < 1e-6)


def unique(bases) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for b in bases:
        if not any(same_base(b, o) for o in out):
            out.append(np.asarray(b, dtype=float))
    return out


def side_of(world, base: np.ndarray) -> tuple[int, int]:
    """Which side of the table a base stands on: (sign along x beyond the ends, sign along y)."""
    t = world.layout.table
    dx = base[0] - t.center[0]
    end = int(np.sign(dx)) if abs(dx) > t.size[0] / 2 else 0
    return end, int(np.sign(base[1] - t.center[1])) if end == 0 else 0


TOO_CLOSE = 0.4  # m from the arm's mount: a point this near is hard to reach straight down (the arm folds)
STEP_BACKS = (0.15, 0.30)  # m: standing poses stepped back from the furniture for such a point


def stepped_back(poses, xy) -> list[np.ndarray]:
    """The standing ``poses`` within :data:`TOO_CLOSE` of ``xy``, stepped back from the furniture by
    each of :data:`STEP_BACKS` (a lid 8 cm from the table's edge stood 23 cm from the mount at the
    edge and no grasp reached it: generated scene n15 H5 seed 9712)."""
    return [b + d * np.array([-np.cos(b[2]), -np.sin(b[2]), 0.0]) for d in STEP_BACKS for b in poses
            if shoulder_distance(b, xy) < TOO_CLOSE]


def base_candidates(world, xy, surface: str, current: np.ndarray, step_back: bool = True) -> list[np.ndarray]:
    """The current base, then the standing poses near ``xy`` (current side of the table first), then
    (``step_back``, at the table) those too close to ``xy`` stepped back (:func:`stepped_back`). Not
    at the cabinet: a place there already steps back from its matched base, and a slot place that
    found a base only farther back turned a re-grasp remedy into a chain of slot swaps that left
    the last object no slot (generated scenes n12 H4 seed 9744 and n15 H4 seed 9709, standard)."""
    near = world.base_poses_near(xy, surface)
    side = side_of(world, current)
    near.sort(key=lambda b: 0 if side_of(world, b) == side else 1)  # stable: nearest first within a side
    back = stepped_back(near, xy) if step_back and surface == "table" else []
    return unique([current, *near, *back])


AROUND_THE_TABLE = 2.0  # m added to a drive's estimate when it changes the side of the table (corners to go round)
TURN_COST = 0.5  # m of driving one radian of turning is counted as


def drive_estimate(world, a: np.ndarray, b: np.ndarray) -> float:
    """A rough length (m) of driving from base ``a`` to ``b`` near the table, to order candidates."""
    d = np.asarray(b, float) - np.asarray(a, float)
    cost = float(np.hypot(d[0], d[1])) + TURN_COST * abs(wrap_angle(d[2]))
    return cost + (AROUND_THE_TABLE if side_of(world, a) != side_of(world, b) else 0.0)


def shared_bases(world, xy, then_xy, current: np.ndarray) -> list[np.ndarray]:
    """Standing poses for a pick at ``xy`` followed by a place at ``then_xy`` on the table, cheapest
    estimated driving first: a pose within :data:`REACH` of both costs the drive to it, any other
    the drive to it plus the carry between the two points; so a stack is built without driving
    between its pick and its place when a nearby pose serves both. The candidates are
    :func:`base_candidates` for ``xy`` and the standing poses near the midpoint."""
    xy, then_xy = np.asarray(xy, float), np.asarray(then_xy, float)
    carry = float(np.linalg.norm(then_xy - xy))
    middle = world.base_poses_near((xy + then_xy) / 2, "table")
    candidates = unique([*base_candidates(world, xy, "table", current, step_back=False), *middle])

    def cost(b: np.ndarray) -> float:
        both = shoulder_distance(b, xy) <= REACH and shoulder_distance(b, then_xy) <= REACH
        return drive_estimate(world, current, b) + (0.0 if both else carry)

    # stable: ties keep base_candidates' order; the stepped-back poses last, as for a pick alone
    return unique([*sorted(candidates, key=cost), *stepped_back(world.base_poses_near(xy, "table"), xy)])


def on_a_limit(world, q: np.ndarray, margin: float = LIMIT_MARGIN) -> bool:
    """A joint within ``margin`` of its datasheet bound: physics can push it past the bound, and the
    next motion from there is refused as an invalid start (seed 655747: joint 7 at 2.8973)."""
    lim = world.config.arm
    return bool(np.any(q < lim.position_min + margin) or np.any(q > lim.position_max - margin))


def aligned_yaws(reference: float, count: int = 4) -> list[float]:
    """``count`` yaws spaced evenly from ``reference`` (rectangles stay aligned with 4)."""
    return [wrap_angle(reference + 2 * np.pi * k / count) for k in range(count)]
