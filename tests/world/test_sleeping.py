"""Resting objects sleep in Bullet (cheaper steps); whatever is moved, held or let go wakes, and
contact queries see sleeping bodies."""

import numpy as np
import pybullet as pb
import pytest

import scenes.world_sleep as world_sleep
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


TABLEWARE = ["plate", "cup", "bowl", "saucer", "mug", "large_plate"]


def test_woken_objects_at_rest_sleep_again_within_a_fraction_of_bullets_timeout(make_world):
    """Bullet wakes the whole island of anything awake (islands come from overlapping bounding
    boxes) and lets it sleep only after 2 s of stillness; the world puts resting objects to sleep
    after REST_LOOKS looks (0.2 s)."""
    world = make_world(sim_scene(TABLEWARE, seed=3))
    settle(world, 2.5)
    assert not world.awake_objects()
    before = world.object_poses()
    world.wake(world.objects)  # as a release beside them wakes their island
    settle(world, 0.3)
    assert not world.awake_objects()
    assert _max_motion(before, world.object_poses()) < 1e-4


def test_without_the_looks_woken_objects_stay_awake(make_world, monkeypatch):
    """The same wake with the looks switched off: Bullet alone keeps them awake (the rule above is
    what puts them to sleep)."""
    monkeypatch.setattr(world_sleep, "REST_LOOK", 1e9)
    world = make_world(sim_scene(TABLEWARE, seed=3))
    settle(world, 2.5)
    world.wake(world.objects)
    settle(world, 0.3)
    assert set(world.awake_objects()) == set(world.objects)


@pytest.mark.parametrize("phase", [0, 7, 13, 19])
def test_a_dropped_object_sleeps_only_once_it_rests_on_its_support(make_world, phase):
    """Dropped 2 cm onto a saucer (a 64 ms fall, longer than a look's period, at four phases of the
    looks), a cup falls, lands and only then sleeps: it rests on the saucer, and the saucer too."""
    world = make_world(sim_scene(["saucer", "cup"], seed=1))
    settle(world, 2.5)
    world.step(phase)
    above = place_on_object(world.object_pose("saucer_0"), world.rest_height("saucer", "cup"))
    above[2, 3] += 0.02
    world.set_object_pose("cup_0", above)
    settle(world, 0.6)
    assert not world.awake_objects()
    assert check_rest(world, "cup_0", "saucer_0").ok


def _sleep_calls(monkeypatch) -> list[int]:
    """The bodies the world asks Bullet to put to sleep from now on."""
    slept = []
    change = pb.changeDynamics

    def spy(body, link, **kw):
        if kw.get("activationState") == pb.ACTIVATION_STATE_SLEEP:
            slept.append(body)
        return change(body, link, **kw)

    monkeypatch.setattr(pb, "changeDynamics", spy)
    return slept


def test_held_objects_are_never_put_to_sleep(make_world, monkeypatch):
    """The held object and its riders move with the hand: the looks leave them awake."""
    world = make_world(sim_scene(["saucer", "cup", "plate"], seed=1))
    world.set_object_pose("cup_0", place_on_object(world.object_pose("saucer_0"), world.rest_height("saucer", "cup")))
    settle(world, 0.5)
    world.attach("saucer_0")
    assert set(world.held) == {"saucer_0", "cup_0"}
    world.wake(world.objects)
    slept = _sleep_calls(monkeypatch)
    settle(world, 0.5)
    held = {world.objects[o].body for o in world.held}
    assert world.objects["plate_0"].body in slept and not held & set(slept)


def test_an_object_touching_the_robot_is_not_put_to_sleep(make_world, monkeypatch):
    """A cup resting on the robot's deck touches the robot, which may move it at any moment: the
    looks leave it to Bullet (which keeps it in the awake robot's island)."""
    world = make_world(sim_scene(["cup", "plate"], seed=1))
    deck = pb.getAABB(world.robot.body, world.robot.link_index["base_link"], physicsClientId=world.client)
    on_deck = world.object_pose("cup_0").copy()
    on_deck[:3, 3] = [(deck[0][0] + deck[1][0]) / 2, deck[0][1] + 0.08, deck[1][2] + 0.002]
    world.set_object_pose("cup_0", on_deck)
    settle(world, 0.3)
    assert world.touching("cup_0", "plate_0") is False and pb.getContactPoints(
        world.robot.body, world.objects["cup_0"].body, physicsClientId=world.client)
    world.wake(world.objects)
    slept = _sleep_calls(monkeypatch)
    settle(world, 0.5)
    assert world.objects["plate_0"].body in slept and world.objects["cup_0"].body not in slept
