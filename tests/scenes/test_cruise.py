"""Which samples of a base drive cruise, and when a carried stack counts as at rest on the hand."""

import numpy as np
import pybullet as pb

from robots.config import base_limits
from scenes.layout_sim import scene_from_categories
from scenes.world import World
from scenes.world_physics import REST_SPEED, carried_at_rest, cruising, settle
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


def test_a_glide_ends_where_it_would_had_every_sample_been_set():
    from scenes.world_physics import glide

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
        assert elapsed == len(samples) * world.time_step
        moved = traj.q[samples[-1]] - traj.q[steady[0]]
        world.restore(snap)  # the base moved by the trajectory's increment, the stack with it rigidly
        np.testing.assert_allclose(base - world.robot.base_pose(), moved, atol=1e-9)
        rel0 = np.linalg.inv(world.object_pose("plate_0")) @ world.object_pose("cup_0")
        np.testing.assert_allclose(np.linalg.inv(plate) @ cup, rel0, atol=1e-6)
