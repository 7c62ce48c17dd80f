"""A timed trajectory replayed in PyBullet physics at 1 kHz (position control) ends on time, on target."""

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from robots.config import arm_limits
from tamp.motion.timing import time_blended, time_stop_at_waypoints

LIM = arm_limits()
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])
PATH = np.stack([READY, READY + [1.2, 0.4, -0.5, 0.6, 0.8, -0.4, 1.0], READY + [1.5, -0.2, 0.3, 0.2, 0.8, 0.3, -0.5]])
TORQUE = [87.0] * 4 + [12.0] * 3  # Franka datasheet joint torque limits


def replay(traj):
    """Stream every 1 ms sample as a position + velocity target, one physics step per sample."""
    c = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        robot = pb.loadURDF("franka_panda/panda.urdf", useFixedBase=True, physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        pb.setTimeStep(traj.dt, physicsClientId=c)
        for j in range(7):
            pb.resetJointState(robot, j, float(traj.q[0, j]), 0.0, physicsClientId=c)
        errors, steps = [], 0
        for k in range(1, traj.samples):
            pb.setJointMotorControlArray(
                robot, list(range(7)), pb.POSITION_CONTROL, targetPositions=traj.q[k].tolist(),
                targetVelocities=traj.dq[k].tolist(), forces=TORQUE, positionGains=[1.0] * 7,
                velocityGains=[1.0] * 7, physicsClientId=c,
            )
            pb.stepSimulation(physicsClientId=c)
            steps += 1
            q = np.array([s[0] for s in pb.getJointStates(robot, range(7), physicsClientId=c)])
            errors.append(np.abs(q - traj.q[k]).max())
        dq = np.array([s[1] for s in pb.getJointStates(robot, range(7), physicsClientId=c)])
        return steps * traj.dt, np.array(errors), q, dq
    finally:
        pb.disconnect(c)


@pytest.mark.parametrize("timing", [time_stop_at_waypoints, time_blended])
def test_replay_ends_within_one_step_of_the_plan_with_small_tracking_error(timing):
    traj = timing(PATH, LIM)
    elapsed, errors, q_end, dq_end = replay(traj)
    assert abs(elapsed - traj.duration) <= 0.001
    assert errors.max() < 0.005  # rad, the whole way
    # at the planned end time the robot is already at the goal and at rest: nothing left to settle
    assert np.abs(q_end - PATH[-1]).max() < 1e-4
    assert np.abs(dq_end).max() < 0.01
    assert errors[-1] < 1e-4
