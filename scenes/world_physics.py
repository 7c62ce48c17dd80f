"""Physics on a :class:`scenes.world.World`: settling, the rest-on-support check, closing the
gripper to contact.

Contact matters during grasp, place, settle and carry, so those run in physics at the world's
500 Hz step with 100 solver iterations (:func:`follow` tracks a 1 kHz trajectory there, gliding
(:func:`glide`) where a drive cruises with its stack at rest on the hand); free motions can be
replayed kinematically. Picking, placing and driving are skills (tamp.skills),
planned whole before they move.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from robots.bullet import pb
from robots.kinematics import base_transform, matrix_to_pose, pose_to_matrix
from scenes.world import World
from scenes.world_sleep import REST_SPIN, resting

SETTLE_SECONDS = 0.5
HEIGHT_TOL = 0.004  # m
CENTRE_TOL = 0.01  # m: the least centre offset tolerated (placement error plus settling)
# Tolerances and their physical reason: HEIGHT_TOL 4 mm is what contact penetration and a nested
# object settling in its well leave; TILT_TOL 0.05 rad (2.9 deg) tells an object lying flat from one
# resting on a rim or an edge; DISPLACEMENT_TOL 1 cm tells a release that settled from one that
# slid or toppled. On an object support the centre may be off by up to half the difference between
# the support's outline and the upper object's contact size (at least CENTRE_TOL): its contact area
# still lies on the support (a cup slid 11.5 mm on a 15 cm saucer while carried still rests on it).
TILT_TOL = 0.05  # rad
DISPLACEMENT_TOL = 0.01  # m between the placed pose and the settled one
CONTACT_DISTANCE = 0.0005  # m: a finger closer than this touches
CONTACT_PERIOD = 0.01  # s: how often closing fingers are checked for contact


@dataclass(frozen=True)
class RestCheck:
    """Whether an object rests on its intended support, with the measured numbers."""

    object_id: str
    support: str
    ok: bool
    touching: bool
    height_error: float
    centre_offset: float
    tilt: float
    displacement: float
    reasons: tuple[str, ...] = field(default_factory=tuple)


def follow(world: World, q: np.ndarray, dq: np.ndarray, dt: float, group: str, hold_arm: np.ndarray | None = None,
           each: Callable[[int], None] | None = None, cruise: bool = False) -> None:
    """Track a timed trajectory (samples ``q`` / ``dq`` every ``dt``, the first one where the robot
    stands) in physics: one world step per ``world.time_step``, commanding the sample at that
    step's end as a position + velocity target, and the last sample always. ``group`` "base" or
    "arm"; ``hold_arm``: the arm's target while the base moves; ``each(k)``: called after the step
    that reached sample k (frames, measurements). ``cruise`` (base only): where the base drives at
    constant velocity, everything it carries is at rest on it and nothing else moves,
    :func:`glide` instead of stepping."""
    stride = max(1, int(round(world.time_step / dt)))
    last = len(q) - 1
    ks = [*range(stride, last, stride), last] if last > 0 else []
    steady = cruising(q, dq, dt) if cruise and group == "base" else None
    i = 0
    while i < len(ks):
        # the glide runs from the last stepped sample on, so the one before this must cruise too
        if steady is not None and steady[ks[i]] and steady[ks[i] - 1] and carried_at_rest(world) \
                and others_at_rest(world):
            j = i
            while j + 1 < len(ks) and steady[ks[j + 1]]:
                j += 1
            glide(world, q, dq, ks[i - 1] if i else 0, ks[i:j + 1], each)
            i = j + 1  # the last sample never cruises: the next one is stepped, commanded as usual
            continue
        k = ks[i]
        if group == "base":
            world.command(base=q[k], base_velocity=dq[k], arm=hold_arm)
        else:
            world.command(arm=q[k], arm_velocity=dq[k])
        world.step(1)
        if each is not None:
            each(k)
        i += 1


CRUISE_ACCELERATION = 1e-3  # m/s^2 and rad/s^2: a base commanded to accelerate less than this cruises


def cruising(q: np.ndarray, dq: np.ndarray, dt: float) -> np.ndarray:
    """(N,) True at the samples of a base trajectory where it moves at constant velocity: the
    acceleration over the sample before and the one after below CRUISE_ACCELERATION on every axis."""
    acc = np.abs(np.diff(np.asarray(dq, dtype=float), axis=0)) / dt
    flat = np.all(acc < CRUISE_ACCELERATION, axis=1)
    out = np.zeros(len(q), dtype=bool)
    out[1:-1] = flat[:-1] & flat[1:]
    return out


def carried_at_rest(world: World) -> bool:
    """Whether the arm holds still and every rider rests on the held object (relative speeds
    below REST_SPEED / REST_SPIN): then a constant-velocity drive changes nothing between them."""
    g = world.grasp
    if g is None:
        return False
    c = world.client
    if np.abs(world.robot.arm_velocity()).max() > REST_SPIN:
        return False
    held = world.objects[g.object_id].body
    p0 = np.array(pb.getBasePositionAndOrientation(held, physicsClientId=c)[0])
    v0, w0 = (np.array(v) for v in pb.getBaseVelocity(held, physicsClientId=c))
    for rid in g.riders:
        body = world.objects[rid].body
        p = np.array(pb.getBasePositionAndOrientation(body, physicsClientId=c)[0])
        v, w = (np.array(x) for x in pb.getBaseVelocity(body, physicsClientId=c))
        if not resting(v - (v0 + np.cross(w0, p - p0)), w - w0):
            return False
    return True


def others_at_rest(world: World) -> bool:
    """Whether every object not held moves slower than REST_SPEED (a glide would freeze it)."""
    held = set(world.held)
    return all(resting(*pb.getBaseVelocity(ob.body, physicsClientId=world.client))
               for oid, ob in world.objects.items() if oid not in held)


def glide(world: World, q: np.ndarray, dq: np.ndarray, start: int, samples: list[int],
          each: Callable[[int], None] | None = None) -> None:
    """Advance a cruising base drive over ``samples`` without stepping physics: the base by the
    trajectory's increments from sample ``start`` (keeping its tracking error), and everything it
    holds by the same planar rigid motion, with that motion's velocity; the world's clock advances
    one step per sample. At constant velocity, with nothing moving relative to the base, physics
    would do the same (a uniformly moving frame; a steady turn's constant centripetal load).
    The arm holds still relative to the base (its joint velocities set to zero, as
    :func:`carried_at_rest` found them within REST_SPIN). ``each(k)``: called at every sample,
    the state set there; without it only the last is set."""
    if world.grasp is None:
        raise ValueError("glide(): nothing is held")
    c, robot = world.client, world.robot
    b0 = robot.base_pose()
    to_base = np.linalg.inv(base_transform(b0))
    bodies = [world.objects[o].body for o in world.grasp.held]
    in_base = [to_base @ pose_to_matrix(*pb.getBasePositionAndOrientation(b, physicsClientId=c)) for b in bodies]
    for joint, angle in zip(robot.arm_joints, robot.arm_q(), strict=True):
        pb.resetJointState(robot.body, joint, float(angle), 0.0, physicsClientId=c)
    for k in samples if each is not None else samples[-1:]:
        b = b0 + (q[k] - q[start])
        vx, vy, w = (float(v) for v in dq[k])
        for joint, value, rate in zip(robot.base_joints, b, (vx, vy, w), strict=True):
            pb.resetJointState(robot.body, joint, float(value), rate, physicsClientId=c)
        frame = base_transform(b)
        for body, rel in zip(bodies, in_base, strict=True):
            now = frame @ rel
            rx, ry = now[0, 3] - b[0], now[1, 3] - b[1]
            pb.resetBasePositionAndOrientation(body, *matrix_to_pose(now), physicsClientId=c)
            pb.resetBaseVelocity(body, [vx - w * ry, vy + w * rx, 0.0], [0.0, 0.0, w], physicsClientId=c)
        if each is not None:
            world.time += world.time_step
            each(k)
    if each is None:
        world.time += len(samples) * world.time_step


def settle(world: World, seconds: float = SETTLE_SECONDS) -> None:
    """Let physics run for ``seconds`` with the robot holding still."""
    world.step(int(round(seconds / world.time_step)))


def support_tolerance(lower: str, upper: str) -> float:
    """How far (m) ``upper``'s centre may be from ``lower``'s while its contact area still lies on
    ``lower``: half the difference of ``lower``'s outline and ``upper``'s contact size, at least
    CENTRE_TOL (categories outside the catalogue: CENTRE_TOL)."""
    from tamp.catalogue import CATALOGUE

    low, up = CATALOGUE.get(lower), CATALOGUE.get(upper)
    if low is None or up is None:
        return CENTRE_TOL
    return max(CENTRE_TOL, 0.5 * (low.footprint - up.base))


def check_rest(
    world: World, object_id: str, support: str, *, placed: np.ndarray | None = None,
    expected_xy: tuple[float, float] | None = None, centre_tol: float | None = None,
) -> RestCheck:
    """Does ``object_id`` rest on ``support`` (an object id, 'table' or 'cabinet')?

    Checks contact with the support, the frame height against the support's top (rest height for
    an object support), the centre over the support (or over ``expected_xy`` on a surface), tilt,
    and, when ``placed`` (the pose it was released at) is given, the displacement since.
    ``centre_tol``: the centre bound on a surface instead of CENTRE_TOL (the final in-slot check's).
    """
    pose = world.object_pose(object_id)
    reasons = []
    if support in world.objects and centre_tol is not None:
        raise ValueError(f"centre_tol is for a surface support, not {support!r} (its bound is support_tolerance)")
    if support in world.objects:
        below = world.object_pose(support)
        expected_z = below[2, 3] + world.rest_height(world.category(support), world.category(object_id))
        centre = below[:2, 3]
        centre_tol = support_tolerance(world.category(support), world.category(object_id))
    else:
        expected_z = world.support_surface(support)
        centre = np.asarray(expected_xy if expected_xy is not None else pose[:2, 3], dtype=float)
        centre_tol = CENTRE_TOL if centre_tol is None else centre_tol
    touching = world.touching(object_id, support)
    height_error = float(pose[2, 3] - expected_z)
    centre_offset = float(np.linalg.norm(pose[:2, 3] - centre))
    tilt = float(np.arccos(np.clip(pose[2, 2], -1.0, 1.0)))
    displacement = float(np.linalg.norm(pose[:3, 3] - placed[:3, 3])) if placed is not None else 0.0
    if not touching:
        reasons.append(f"not touching {support}")
    if abs(height_error) > HEIGHT_TOL:
        reasons.append(f"height {height_error * 1000:+.1f} mm off the support's rest height")
    if centre_offset > centre_tol:
        reasons.append(f"centre {centre_offset * 1000:.1f} mm from the support's centre")
    if tilt > TILT_TOL:
        reasons.append(f"tilted {np.degrees(tilt):.1f} deg")
    if displacement > DISPLACEMENT_TOL:
        reasons.append(f"moved {displacement * 1000:.1f} mm after release")
    return RestCheck(object_id, support, not reasons, touching, height_error, centre_offset, tilt,
                     displacement, tuple(reasons))


def close_gripper(world: World, object_id: str, max_seconds: float = 1.5) -> float:
    """Close the fingers (physics, Franka Hand speed) until both touch ``object_id``; returns the width.

    Raises RuntimeError when the fingers close without touching it on both sides.
    """
    robot = world.robot
    body = world.objects[object_id].body
    world.command(gripper=0.0)
    steps = int(round(max_seconds / world.time_step))
    every = max(1, int(round(CONTACT_PERIOD / world.time_step)))
    for k in range(steps):
        world.step(1)
        if k % every == 0:
            pb.performCollisionDetection(physicsClientId=world.client)
            pts = pb.getContactPoints(robot.body, body, physicsClientId=world.client)
            sides = [any(p[3] == link and p[8] < CONTACT_DISTANCE for p in pts) for link in robot.finger_links]
            if all(sides):
                width = robot.gripper_width()
                world.command(gripper=max(0.0, width - 0.002))  # squeeze lightly, hold there
                return width
    raise RuntimeError(f"close_gripper: the fingers closed to {robot.gripper_width() * 1000:.1f} mm "
                       f"without touching {object_id} on both sides")
