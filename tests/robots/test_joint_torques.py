"""The arm's inverse dynamics with a held load: it matches PyBullet's motors holding still and the
finite-difference dynamics of the load moving, and carrying motions are timed within the joint
torques (tamp.motion.carry_limits.arm_carry_timing; the skills' MotionPlanner refuses what the arm
cannot hold)."""

from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest

from robots.config import arm_limits
from robots.kinematics import rot_x, tcp_transform, transform
from scenes.world_physics import settle
from tamp.motion.carry_limits import (
    TORQUE_SAFETY,
    CarryLimit,
    TorqueDemand,
    TorqueLimitError,
    arm_carry_timing,
    torque_demand,
)
from tamp.motion.timing import time_stop_at_waypoints

REACH_OUT = np.array([0.04, 1.11, 0.23, -0.82, -0.22, 1.91, -1.98])  # a pot lifted at the table's far edge
FREE_FLOOR = np.array([0.0, -2.5, 0.0])  # a base pose away from the furniture
RIM = transform(None, (0.0, 0.1, 0.0))  # the object's frame 10 cm beside the TCP (a rim grasp)


@pytest.fixture(scope="module")
def world():
    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    w = World(generate_sim_scene(6, 3, 11))
    yield w
    w.close()


def _hold(world, oid: str, arm: np.ndarray) -> np.ndarray:
    """Hold ``oid`` 10 cm beside the TCP at ``arm`` in physics until it settles: the motor torques."""
    world.set_robot(base=FREE_FLOOR, arm=arm)
    world.set_object_pose(oid, world.robot.tcp_transform() @ RIM)
    world.attach(oid, riders=[])
    world.robot.hold()
    settle(world, 1.5)
    return np.array([s[3] for s in pb.getJointStates(world.robot.body, world.robot.arm_joints,
                                                     physicsClientId=world.client)])


@pytest.mark.parametrize("arm", [None, REACH_OUT], ids=["home", "reach_out"])
def test_the_modelled_hold_matches_the_simulated_motors(world, arm):
    oid = max(world.objects, key=lambda o: world.objects[o].spec.mass)
    try:
        motors = _hold(world, oid, world.config.home if arm is None else arm)
        q, loads = world.robot.arm_q(), world.held_loads()
        assert np.linalg.norm(loads[0][1][:2]) > 0.08  # the load's lever is the rim offset
        modelled, without = world.robot.joint_torques(q, loads=loads), world.robot.joint_torques(q)
        assert np.allclose(modelled, motors, atol=0.5), (modelled, motors)
        assert np.abs(without - motors).max() > 1.0  # the load counts
    finally:
        world.detach()
        world.reset()


def test_the_moving_load_term_is_its_finite_difference_dynamics(world):
    """tau(load) - tau(no load) = J_p^T m (a_p - g), with J_p and a_p = d^2 p / dt^2 by finite
    differences of the load point along q + dq t + ddq t^2 / 2."""
    rng = np.random.default_rng(3)
    world.set_robot(base=FREE_FLOOR)
    base = world.robot.base_pose()
    mass, com = 1.8, np.array([0.03, 0.12, 0.05])
    point = lambda q: (tcp_transform(q, base) @ np.r_[com, 1.0])[:3]  # noqa: E731
    for _ in range(3):
        q, dq, ddq = REACH_OUT + rng.uniform(-0.3, 0.3, 7), rng.uniform(-1, 1, 7), rng.uniform(-5, 5, 7)
        h = 1e-4
        jac = np.array([(point(q + h * e) - point(q - h * e)) / (2 * h) for e in np.eye(7)]).T
        t = 1e-3
        a = (point(q + dq * t + ddq * t**2 / 2) - 2 * point(q) + point(q - dq * t + ddq * t**2 / 2)) / t**2
        expected = jac.T @ (mass * (a - np.array([0.0, 0.0, -9.81])))
        got = world.robot.joint_torques(q, dq, ddq, ((mass, com),)) - world.robot.joint_torques(q, dq, ddq)
        assert np.allclose(got, expected, rtol=1e-3, atol=1e-3)
    world.reset()


def test_the_speed_factor_brings_every_element_within_the_bound():
    moving = np.array([[0.9, -0.2], [0.3, -0.95], [0.1, 0.5]])
    static = np.array([[0.7, 0.1], [0.2, -0.3], [0.1, 0.1]])
    s2 = TorqueDemand(moving, static).speed_squared(0.8)
    slowed = static + s2 * (moving - static)
    assert np.abs(slowed).max() == pytest.approx(0.8)
    assert TorqueDemand(static, static).speed_squared(0.8) == 1.0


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
    demand = torque_demand(fast, _torques(world, heavy), tau)
    assert demand.hold < TORQUE_SAFETY < demand.peak  # it can hold the pot, not lift it at full speed
    slow, _ = arm_carry_timing(lift, lim, carry, poses, torques_at=_torques(world, heavy), torque_limits=tau)
    assert TORQUE_SAFETY * 0.9 < torque_demand(slow, _torques(world, heavy), tau).peak <= TORQUE_SAFETY
    assert slow.duration > fast.duration and "torque" in slow.note
    with pytest.raises(TorqueLimitError, match="joint 2"):
        arm_carry_timing(lift, lim, carry, poses, torques_at=_torques(world, ((4.0, heavy[0][1]),)),
                         torque_limits=tau)
    with pytest.raises(ValueError, match="go together"):
        arm_carry_timing(lift, lim, carry, poses, torques_at=_torques(world, heavy))


def test_the_planner_refuses_a_carry_the_arm_cannot_hold():
    """A 6 kg pot with a cup in it, held at the table's far edge: no timing of its lift is within
    joint 2's torque, and the motion planner says so (not "riders would slide")."""
    from scenes.layout_sim import scene_from_categories
    from scenes.world import World
    from tamp.skills.candidates import lifted
    from tamp.skills.command import PHYSICS
    from tamp.skills.planner import ArmOverload, MotionPlanner

    scene = scene_from_categories(["pot", "cup"], 0, "heavy")
    scene = replace(scene, objects=tuple(replace(o, weight=6.0) if o.category == "pot" else o for o in scene.objects))
    with World(scene) as w:
        w.set_robot(base=FREE_FLOOR, arm=REACH_OUT)
        tcp = w.robot.tcp_transform()
        upright = RIM @ transform(rot_x(np.pi))  # the pot's z axis up, against the TCP's (an upside-down
        # pot's riders would slide first: tamp.motion.level.tilt_sines)
        w.set_object_pose("pot_0", tcp @ upright)
        w.set_object_pose("cup_0", tcp @ upright @ transform(None, (0.0, 0.0, w.rest_height("pot", "cup"))))
        w.attach("pot_0", riders=["cup_0"])
        mp = MotionPlanner(w)
        with pytest.raises(ArmOverload, match="joint 2"):
            mp.arm_line(lifted(tcp, 0.05), lambda q: True, "retreat", "lift pot_0", PHYSICS)
