"""Which samples of a base drive cruise, and when a carried stack counts as at rest on the hand."""

import numpy as np
import pybullet as pb
import pytest

from robots.config import base_limits
from scenes.layout_sim import scene_from_categories
from scenes.world import World
from scenes.world_physics import (
    carried_at_rest,
    cruising,
    glide,
    others_at_rest,
    settle,
)
from scenes.world_sleep import REST_SPEED, REST_SPIN
from tamp.motion.timing import time_stop_at_waypoints


def test_only_the_constant_velocity_stretch_of_a_drive_cruises():
    traj = time_stop_at_waypoints(np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 1.0]]), base_limits())
    steady = cruising(traj.q, traj.dq, traj.dt)
    acc = np.abs(traj.ddq).max(axis=1)
    assert steady.any() and not steady[0] and not steady[-1]
    assert np.all(acc[steady] < 1e-2)  # never where the profile accelerates
    assert np.all(np.abs(traj.dq[steady]).max(axis=1) > 0.1)  # it moves there
    idx = np.flatnonzero(steady)
    assert np.all(np.diff(idx) == 1)  # one stretch: accelerate, cruise, brake


def test_a_drive_that_never_reaches_constant_velocity_never_cruises():
    traj = time_stop_at_waypoints(np.array([[0.0, 0.0, 0.0], [0.02, 0.0, 0.0]]), base_limits())
    assert not cruising(traj.q, traj.dq, traj.dt).any()


def test_a_stack_rests_on_the_hand_until_a_rider_moves_on_it():
    scene = scene_from_categories(["plate", "cup"], 0, "cruise")
    with World(scene) as world:
        settle(world, 0.3)
        assert not carried_at_rest(world)  # nothing held
        world.attach("plate_0", riders=["cup_0"])
        settle(world, 0.3)
        assert carried_at_rest(world)
        body = world.objects["cup_0"].body
        pb.resetBaseVelocity(body, [3 * REST_SPEED, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=world.client)
        assert not carried_at_rest(world)
        pb.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=world.client)
        assert carried_at_rest(world)
        joint = world.robot.arm_joints[3]
        pb.resetJointState(world.robot.body, joint, float(world.robot.arm_q()[3]), 3 * REST_SPIN,
                           physicsClientId=world.client)
        assert not carried_at_rest(world)  # the arm still swings


def test_a_glide_waits_while_anything_else_moves():
    scene = scene_from_categories(["plate", "cup", "bowl"], 0, "others")
    with World(scene) as world:
        settle(world, 0.3)
        world.attach("plate_0", riders=["cup_0"])
        assert others_at_rest(world)
        pb.resetBaseVelocity(world.objects["bowl_0"].body, [0.0, 3 * REST_SPEED, 0.0], [0.0, 0.0, 0.0],
                             physicsClientId=world.client)
        assert not others_at_rest(world)
        pb.resetBaseVelocity(world.objects["cup_0"].body, [0.0, 3 * REST_SPEED, 0.0], [0.0, 0.0, 0.0],
                             physicsClientId=world.client)
        pb.resetBaseVelocity(world.objects["bowl_0"].body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                             physicsClientId=world.client)
        assert others_at_rest(world)  # a held rider is not one of the others


def test_a_glide_gives_what_it_carries_the_velocity_of_its_motion():
    scene = scene_from_categories(["plate", "cup"], 0, "velocity")
    traj = time_stop_at_waypoints(np.array([[0.0, 0.0, 0.0], [2.0, 0.5, 1.0]]), base_limits())
    steady = np.flatnonzero(cruising(traj.q, traj.dq, traj.dt))
    with World(scene) as world:
        settle(world, 0.3)
        world.attach("plate_0", riders=["cup_0"])
        seen = []

        def look(k: int) -> None:
            body = world.objects["cup_0"].body
            com = pb.getBasePositionAndOrientation(body, physicsClientId=world.client)[0]  # where the velocity is
            seen.append((np.array(com), np.array(pb.getBaseVelocity(body, physicsClientId=world.client)[0])))

        glide(world, traj.q, traj.dq, int(steady[0]), steady[1:40].tolist(), look)
        positions = np.array([p for p, _ in seen])
        velocities = np.array([v for _, v in seen])
        finite = np.diff(positions, axis=0) / traj.dt
        np.testing.assert_allclose(finite, 0.5 * (velocities[1:] + velocities[:-1]), atol=1e-4)
        assert np.linalg.norm(velocities[-1][:2]) > 0.5  # it moves with the base


def test_a_glide_ends_where_it_would_had_every_sample_been_set():
    scene = scene_from_categories(["plate", "cup"], 0, "glide")
    traj = time_stop_at_waypoints(np.array([[0.0, 0.0, 0.0], [2.0, 0.5, 1.0]]), base_limits())
    steady = np.flatnonzero(cruising(traj.q, traj.dq, traj.dt))
    assert steady.size > 100
    samples = steady[1::2].tolist()
    with World(scene) as world:
        settle(world, 0.3)
        world.attach("plate_0", riders=["cup_0"])
        snap = world.snapshot()
        ends = []
        for each in (None, lambda k: None):
            world.restore(snap)
            t0 = world.time
            glide(world, traj.q, traj.dq, int(steady[0]), samples, each)
            ends.append((world.robot.base_pose(), world.object_pose("plate_0"), world.object_pose("cup_0"), world.time - t0))
        for a, b in zip(*ends, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9)
        base, plate, cup, elapsed = ends[0]
        assert elapsed == pytest.approx(len(samples) * world.time_step, abs=1e-12)
        moved = traj.q[samples[-1]] - traj.q[steady[0]]
        world.restore(snap)  # the base moved by the trajectory's increment, the stack with it rigidly
        np.testing.assert_allclose(base - world.robot.base_pose(), moved, atol=1e-9)
        rel0 = np.linalg.inv(world.object_pose("plate_0")) @ world.object_pose("cup_0")
        np.testing.assert_allclose(np.linalg.inv(plate) @ cup, rel0, atol=1e-6)
