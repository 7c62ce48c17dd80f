"""A plain PyBullet Panda (pybullet_data) on the floor with a box obstacle, for the motion tests.

Independent of robots/ and scenes/ so the motion layer is tested on its own: FK, IK (PyBullet's,
seeded, checked), self-collision pairs (links that never touch in free motion), and a box.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from robots.config import arm_limits
from robots.kinematics import matrix_to_pose, pose_to_matrix
from tamp.motion.collision import CollisionChecker

ARM_JOINTS = tuple(range(7))
HAND, LEFT, RIGHT, TCP = 8, 9, 10, 11  # pybullet_data panda.urdf link indices
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])


@dataclass
class PandaBox:
    client: int
    robot: int
    box: int
    floor: int
    self_pairs: list[tuple[int, int]]
    ready = READY
    tcp, hand, fingers = TCP, HAND, (LEFT, RIGHT)

    def checker(self, **kw) -> CollisionChecker:
        kw.setdefault("self_pairs", self.self_pairs)
        return CollisionChecker(self.client, self.robot, ARM_JOINTS, [self.box, self.floor], **kw)

    def fk(self, q: np.ndarray) -> np.ndarray:
        for j, v in zip(ARM_JOINTS, q, strict=True):
            pb.resetJointState(self.robot, j, float(v), physicsClientId=self.client)
        st = pb.getLinkState(self.robot, TCP, computeForwardKinematics=True, physicsClientId=self.client)
        return pose_to_matrix(st[4], st[5])

    def ik(self, pose: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        lim = arm_limits()
        pos, orn = matrix_to_pose(pose)
        q = np.asarray(seed, dtype=float)
        for _ in range(30):  # PyBullet's IK starts from the current joints: restart it from its last answer
            self.fk(q)
            sol = pb.calculateInverseKinematics(
                self.robot, TCP, pos, orn, lowerLimits=list(lim.position_min) + [0, 0],
                upperLimits=list(lim.position_max) + [0.04, 0.04],
                jointRanges=list(lim.position_max - lim.position_min) + [0.04, 0.04],
                restPoses=list(q) + [0.02, 0.02], maxNumIterations=200, residualThreshold=1e-6,
                physicsClientId=self.client,
            )
            q = np.array(sol[:7])
            err = self.fk(q)[:3, 3] - pose[:3, 3]
            if np.linalg.norm(err) < 1e-4:
                return q if lim.contains(q) else None
        return None


def _self_pairs(client: int, robot: int) -> list[tuple[int, int]]:
    """Link pairs that are apart in most random configurations (adjacent/always-touching excluded)."""
    links = [j for j in range(pb.getNumJoints(robot, physicsClientId=client))
             if pb.getCollisionShapeData(robot, j, physicsClientId=client)]
    lim = arm_limits()
    rng = np.random.default_rng(0)
    touching = dict.fromkeys(itertools.combinations(links, 2), 0)
    samples = 60
    for _ in range(samples):
        q = rng.uniform(lim.position_min, lim.position_max)
        for j, v in zip(ARM_JOINTS, q, strict=True):
            pb.resetJointState(robot, j, float(v), physicsClientId=client)
        for a, b in touching:
            if pb.getClosestPoints(robot, robot, 0.0, a, b, physicsClientId=client):
                touching[(a, b)] += 1
    return [pair for pair, n in touching.items() if n < samples // 2 and pair[1] - pair[0] > 1]


@pytest.fixture(scope="session")
def panda_box():
    client = pb.connect(pb.DIRECT)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    robot = pb.loadURDF("franka_panda/panda.urdf", useFixedBase=True,
                        flags=pb.URDF_USE_SELF_COLLISION, physicsClientId=client)
    # the fixed base link sits at z=0; broadphase never pairs two static bodies, so keep them apart
    floor = pb.loadURDF("plane.urdf", [0, 0, -0.01], physicsClientId=client)
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.06, 0.25, 0.25], physicsClientId=client)
    box = pb.createMultiBody(0, shape, basePosition=[0.6, 0.0, 0.25], physicsClientId=client)
    world = PandaBox(client, robot, box, floor, _self_pairs(client, robot))
    yield world
    pb.disconnect(client)


@pytest.fixture(scope="session")
def exported_run(tmp_path_factory):
    """One successful `tamp run --export` of a small generated sim scene, shared by the session.

    Made with the CLI, as a user would: ``tamp scene generate --objects 4 --max-height 2 --seed S
    --layout sim`` then ``tamp run --seed S --export``, for the first of seeds 1, 2, 3 whose run
    succeeds (the export tests need a complete run, not a particular one; the executor is tested
    elsewhere). Tests copy it before changing anything.
    """
    import tamp.cli

    root = tmp_path_factory.mktemp("exported_run")
    for seed in ("1", "2", "3"):
        scene = root / f"scene_{seed}.json"
        assert tamp.cli.main(["scene", "generate", "--objects", "4", "--max-height", "2", "--seed", seed,
                              "--layout", "sim", "-o", str(scene)]) == 0
        if tamp.cli.main(["run", str(scene), "--seed", seed, "--export", str(root / f"exp_{seed}"), "--quiet"]) == 0:
            return root / f"exp_{seed}"
    pytest.fail("none of the small generated scenes ran to success")
