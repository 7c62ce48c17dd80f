"""The arm's inverse dynamics with a held load: it matches PyBullet's motors, and carrying motions
are timed within the joint torques (tamp.motion.carry_limits.arm_carry_timing)."""

import numpy as np
import pybullet as pb
import pytest

from robots.config import arm_limits
from tamp.motion.carry_limits import (
    TORQUE_SAFETY,
    CarryLimit,
    TorqueLimitError,
    arm_carry_timing,
    torque_demand,
)
from tamp.motion.timing import time_stop_at_waypoints

REACH_OUT = np.array([0.04, 1.11, 0.23, -0.82, -0.22, 1.91, -1.98])  # a pot lifted at the table's far edge


@pytest.fixture(scope="module")
def world():
    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    w = World(generate_sim_scene(6, 3, 11))
    yield w
    w.close()


def _hold(world, oid: str, arm: np.ndarray) -> tuple[np.ndarray, tuple]:
    """Hold ``oid`` in the hand at ``arm`` in physics until it settles, the base standing on free
    floor: (motor torques, loads)."""
    world.set_robot(base=np.array([0.0, -2.5, 0.0]), arm=arm)
    world.set_object_pose(oid, world.robot.tcp_transform())
    world.attach(oid, riders=[])
    world.robot.hold()
    world.step(1500)
    motors = np.array([s[3] for s in pb.getJointStates(world.robot.body, world.robot.arm_joints,
                                                        physicsClientId=world.client)])
    return motors, world.held_loads()


@pytest.mark.parametrize("arm", [None, REACH_OUT], ids=["home", "reach_out"])
def test_the_modelled_hold_matches_the_simulated_motors(world, arm):
    oid = max(world.objects, key=lambda o: world.objects[o].spec.mass)
    try:
        motors, loads = _hold(world, oid, world.config.home if arm is None else arm)
        q = world.robot.arm_q()
        modelled = world.robot.joint_torques(q, loads=loads)
        without = world.robot.joint_torques(q)
        assert np.abs(modelled - motors).max() < 0.05 * np.abs(motors).max()
        assert np.abs(without - motors).max() > 3 * np.abs(modelled - motors).max()  # the load counts
    finally:
        world.detach()
        world.reset()


def _torques(world, loads):
    return lambda q, dq, ddq: world.robot.joint_torques(q, dq, ddq, loads)


def test_a_loaded_lift_is_slowed_within_the_torques_and_an_impossible_hold_is_refused(world):
    world.reset()
    world.set_robot(arm=REACH_OUT)
    heavy = ((1.8, np.array([0.0, 0.12, 0.05])),)  # a pot with its riders, held at its rim
    lift = np.array([REACH_OUT, REACH_OUT + [0.0, -0.12, 0.0, 0.2, 0.0, -0.05, 0.0]])
    carry, lim, tau = CarryLimit((0.8, 0.0), 2.0), arm_limits(), world.config.torque
    poses = lambda q: [np.eye(4)]  # noqa: E731 - no riders' friction demand in this test
    fast = time_stop_at_waypoints(lift, lim)
    peak, static, _ = torque_demand(fast, _torques(world, heavy), tau)
    assert static < TORQUE_SAFETY < peak  # it can hold the pot, not lift it at full speed
    slow, _ = arm_carry_timing(lift, lim, carry, poses, torques_at=_torques(world, heavy), torque_limits=tau)
    assert torque_demand(slow, _torques(world, heavy), tau)[0] <= TORQUE_SAFETY
    assert slow.duration > fast.duration and "torque" in slow.note
    with pytest.raises(TorqueLimitError, match="joint 2"):
        arm_carry_timing(lift, lim, carry, poses, torques_at=_torques(world, ((4.0, heavy[0][1]),)),
                         torque_limits=tau)
