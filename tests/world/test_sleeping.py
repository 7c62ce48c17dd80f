"""Resting objects sleep in Bullet (cheaper steps); whatever is moved, held or let go wakes, and
contact queries see sleeping bodies."""

import numpy as np

from scenes.world_physics import check_rest, settle
from tamp.grasps import place_on_object

from .conftest import sim_scene


def _max_motion(before: dict, after: dict) -> float:
    return max(float(np.abs(before[k] - after[k]).max()) for k in before)


def test_objects_at_rest_fall_asleep_and_stay_exactly_still(make_world):
    world = make_world(sim_scene(["plate", "cup", "bowl", "saucer"], seed=3))
    settle(world, 2.5)  # Bullet's multibody sleep timeout is 2 s of stillness
    before = world.object_poses()
    settle(world, 0.5)
    assert _max_motion(before, world.object_poses()) == 0.0  # awake, they creep by ~1e-5 m


def test_a_sleeping_object_moved_kinematically_falls_when_let_go(make_world):
    world = make_world(sim_scene(["plate", "cup"], seed=3))
    settle(world, 2.5)
    lifted = world.object_pose("cup_0").copy()
    lifted[2, 3] += 0.02
    world.set_object_pose("cup_0", lifted)  # a teleport wakes it
    settle(world, 0.5)
    assert check_rest(world, "cup_0", "table", expected_xy=tuple(lifted[:2, 3])).ok


def _lift_held(world, low=0.001, high=0.003) -> float:
    """Raise the arm (kinematically, the held bodies teleported with the hand) by a small shoulder
    turn that lifts the held object 1-3 mm; returns the lift."""
    _, arm, _ = world.robot_state()
    z0 = world.object_pose(world.grasp.object_id)[2, 3]
    for delta in np.linspace(0.001, 0.05, 50):
        for sign in (1.0, -1.0):
            q = arm.copy()
            q[1] += sign * delta
            world.set_robot(arm=q)
            dz = world.object_pose(world.grasp.object_id)[2, 3] - z0
            if low < dz < high:
                return float(dz)
    raise AssertionError("no small shoulder turn lifts the held object 1-3 mm")


def test_a_sleeping_stack_carried_kinematically_rests_after_release(make_world):
    """Attach and detach wake the held object and its riders: a sleeping stack carried without
    physics (teleported with the hand) and let go just above the table settles instead of hovering."""
    world = make_world(sim_scene(["saucer", "cup"], seed=1))
    world.set_object_pose("cup_0", place_on_object(world.object_pose("saucer_0"), world.rest_height("saucer", "cup")))
    settle(world, 2.5)
    before = world.object_poses()
    settle(world, 0.2)
    assert _max_motion(before, world.object_poses()) == 0.0  # asleep
    assert world.stack_above("saucer_0") == ["cup_0"]  # found although both sleep
    world.attach("saucer_0")
    assert _lift_held(world) > 0.001
    placed = world.object_pose("saucer_0")
    world.detach()
    world.collision_mode("query")  # drops object-object pairs from the broadphase
    settle(world, 0.5)
    assert check_rest(world, "saucer_0", "table", placed=placed, expected_xy=tuple(placed[:2, 3])).ok
    assert check_rest(world, "cup_0", "saucer_0").ok
    settle(world, 2.5)  # asleep again: the touching check does not rely on Bullet's contact cache
    world.collision_mode("query")
    assert world.touching("cup_0", "saucer_0") and world.touching("saucer_0", "table")
    assert check_rest(world, "cup_0", "saucer_0").ok
