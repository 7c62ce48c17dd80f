"""The mobile Panda as a PyBullet multibody: loading, joint maps, setting and driving joints.

The committed URDF names meshes as ``package://franka_panda/...``; PyBullet only finds meshes next
to the URDF, so loading writes a copy with absolute pybullet_data paths to a temporary folder.
Every call takes the client explicitly (the world owns it; there is no global client id).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pybullet_data

from robots.bullet import pb
from robots.config import DEFAULT_URDF_PATH, RobotConfig, load_robot_config
from robots.kinematics import arm_base_transform, pose_to_matrix, tcp_jacobian, tcp_transform

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
TCP_LINK = "panda_grasptarget"
HAND_LINK = "panda_hand"
FINGER_LINKS = ("panda_leftfinger", "panda_rightfinger")

# position-control gains and forces used when physics drives the robot
BASE_FORCE = 20000.0
FINGER_FORCE = 40.0
ARM_FORCE_SCALE = 1.0  # motor force limit = datasheet torque x this
ARM_POSITION_GAIN = 0.3


def resolved_urdf_text(urdf_path: Path = DEFAULT_URDF_PATH) -> str:
    """The URDF with ``package://franka_panda/`` replaced by pybullet_data's absolute folder."""
    data = Path(pybullet_data.getDataPath()) / "franka_panda"
    return urdf_path.read_text().replace("package://franka_panda/", f"{data.as_posix()}/")


class MobilePanda:
    """Handle on the robot body inside one PyBullet client."""

    def __init__(self, client: int, config: RobotConfig | None = None, urdf_path: Path = DEFAULT_URDF_PATH):
        self.client = client
        self.config = config or load_robot_config()
        with tempfile.TemporaryDirectory(prefix="tamp_urdf_") as folder:
            path = Path(folder) / "panda_mobile.urdf"
            path.write_text(resolved_urdf_text(urdf_path))
            flags = pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_INCLUDE_PARENT
            self.body = pb.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=client)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {"world": -1}
        for j in range(pb.getNumJoints(self.body, physicsClientId=client)):
            info = pb.getJointInfo(self.body, j, physicsClientId=client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.link_name = {v: k for k, v in self.link_index.items()}
        self.arm_joints = tuple(self.joint_index[n] for n in ARM_JOINTS)
        self.base_joints = tuple(self.joint_index[n] for n in BASE_JOINTS)
        self.finger_joints = tuple(self.joint_index[n] for n in FINGER_JOINTS)
        self.movable_joints = tuple(j for j in range(pb.getNumJoints(self.body, physicsClientId=client))
                                    if pb.getJointInfo(self.body, j, physicsClientId=client)[2] != pb.JOINT_FIXED)
        self._arm_columns = np.array([self.movable_joints.index(j) for j in self.arm_joints])  # in inverse dynamics
        self.tcp_link = self.link_index[TCP_LINK]
        self.hand_link = self.link_index[HAND_LINK]
        self.finger_links = tuple(self.link_index[n] for n in FINGER_LINKS)
        self.collision_links = tuple(
            j for j in range(-1, pb.getNumJoints(self.body, physicsClientId=client))
            if pb.getCollisionShapeData(self.body, j, physicsClientId=client)
        )
        for j in range(pb.getNumJoints(self.body, physicsClientId=client)):
            # no joint friction motors: velocity motors are on by default in PyBullet
            pb.setJointMotorControl2(self.body, j, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=client)
        self.set_arm(self.config.home)
        self.set_gripper(self.config.gripper.max_width)
        self.hold()

    # --- kinematic state (resetJointState: no physics, instant) -------------------------------
    def _reset(self, joints: tuple[int, ...], values) -> None:
        vals = np.asarray(values, dtype=float)
        if vals.shape != (len(joints),):
            raise ValueError(f"expected {len(joints)} joint values, got shape {vals.shape}")
        pb.resetJointStatesMultiDof(
            self.body, joints, [[float(v)] for v in vals], targetVelocities=[[0.0]] * len(joints),
            physicsClientId=self.client,
        )

    def set_arm(self, q: np.ndarray) -> None:
        self._reset(self.arm_joints, q)

    def set_base(self, base: np.ndarray | tuple[float, float, float]) -> None:
        self._reset(self.base_joints, base)

    def set_gripper(self, width: float) -> None:
        half = float(np.clip(width, 0.0, self.config.gripper.max_width)) / 2
        self._reset(self.finger_joints, (half, half))

    def _positions(self, joints: tuple[int, ...]) -> np.ndarray:
        states = pb.getJointStates(self.body, joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def arm_q(self) -> np.ndarray:
        return self._positions(self.arm_joints)

    def arm_velocity(self) -> np.ndarray:
        """The arm's joint velocities (rad/s)."""
        states = pb.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)
        return np.array([s[1] for s in states])

    def base_pose(self) -> np.ndarray:
        return self._positions(self.base_joints)

    def gripper_width(self) -> float:
        return float(self._positions(self.finger_joints).sum())

    def link_transform(self, link: int) -> np.ndarray:
        """World pose (4x4) of a link frame (URDF frame, not the inertial frame)."""
        if link == -1:
            pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        else:
            st = pb.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.client)
            pos, orn = st[4], st[5]
        return pose_to_matrix(pos, orn)

    def tcp_transform(self) -> np.ndarray:
        return self.link_transform(self.tcp_link)

    def joint_torques(self, q: np.ndarray, dq: np.ndarray | None = None, ddq: np.ndarray | None = None,
                      loads: tuple[tuple[float, np.ndarray], ...] = ()) -> np.ndarray:
        """Arm joint torques (Nm) for the arm at ``q`` moving with ``dq``, ``ddq`` (zero: holding still
        against gravity), base and fingers standing as they are, with ``loads`` = (mass kg, centre of
        mass in the TCP frame) held rigidly in the hand as point masses (their own rotational inertia
        left out: ~0.2 Nm for a pot at joint 7's acceleration limit): what the motors must give. The
        base is where the robot stands now (set it first to ask about another standing pose).
        A held pot (1.8 kg with its riders) lifted at the table's far edge needed more than joint 2's
        87 Nm; the arm lagged, overshot and threw the cup in it 34 mm (generated scene n12 H5 seed 9505)."""
        q = np.asarray(q, dtype=float)
        dq = np.zeros(7) if dq is None else np.asarray(dq, dtype=float)
        ddq = np.zeros(7) if ddq is None else np.asarray(ddq, dtype=float)
        pos = self._positions(self.movable_joints)
        vel, acc = np.zeros(len(pos)), np.zeros(len(pos))
        arm = self._arm_columns
        pos[arm], vel[arm], acc[arm] = q, dq, ddq
        tau = np.array(pb.calculateInverseDynamics(self.body, pos.tolist(), vel.tolist(), acc.tolist(),
                                                   physicsClientId=self.client))[arm]
        if not loads:
            return tau
        gravity = np.array([0.0, 0.0, pb.getPhysicsEngineParameters(physicsClientId=self.client)["gravityAccelerationZ"]])
        base = self.base_pose()
        tcp, jac = tcp_jacobian(q, arm_base_transform(base))
        h = 1e-3  # rad: the second directional derivative along dq gives the centripetal terms
        moving = bool(np.any(dq))
        if moving:
            tcp_fwd, tcp_back = tcp_transform(q + h * dq, base), tcp_transform(q - h * dq, base)
        for mass, com in loads:
            c = np.r_[np.asarray(com, dtype=float), 1.0]
            p = tcp @ c
            dx, dy, dz = p[:3] - tcp[:3, 3]
            skew = np.array([[0.0, -dz, dy], [dz, 0.0, -dx], [-dy, dx, 0.0]])
            j_point = jac[:3] - skew @ jac[3:]  # v_p = v_tcp + w x d
            accel = j_point @ ddq
            if moving:
                accel = accel + ((tcp_fwd @ c) - 2 * p + (tcp_back @ c))[:3] / h**2
            tau += j_point.T @ (mass * (accel - gravity))
        return tau

    # --- physics drive (position control, used while stepping) --------------------------------
    def hold(self) -> None:
        """Command every joint to stay where it is (call after a kinematic reset)."""
        self.command_arm(self.arm_q())
        self.command_base(self.base_pose())
        self.command_gripper(self.gripper_width())

    def command_arm(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        q = np.asarray(q, dtype=float)
        dq = np.zeros(7) if dq is None else np.asarray(dq, dtype=float)
        pb.setJointMotorControlArray(
            self.body, self.arm_joints, pb.POSITION_CONTROL, targetPositions=q.tolist(),
            targetVelocities=dq.tolist(), forces=(self.config.torque * ARM_FORCE_SCALE).tolist(),
            positionGains=[ARM_POSITION_GAIN] * 7, velocityGains=[1.0] * 7, physicsClientId=self.client,
        )

    def command_base(self, base: np.ndarray, velocity: np.ndarray | None = None) -> None:
        base = np.asarray(base, dtype=float)
        vel = np.zeros(3) if velocity is None else np.asarray(velocity, dtype=float)
        pb.setJointMotorControlArray(
            self.body, self.base_joints, pb.POSITION_CONTROL, targetPositions=base.tolist(),
            targetVelocities=vel.tolist(), forces=[BASE_FORCE] * 3, positionGains=[0.3] * 3,
            velocityGains=[1.0] * 3, physicsClientId=self.client,
        )

    def command_gripper(self, width: float, force: float = FINGER_FORCE) -> None:
        half = float(np.clip(width, 0.0, self.config.gripper.max_width)) / 2
        speed = self.config.gripper.max_speed / 2
        for j in self.finger_joints:
            pb.setJointMotorControl2(
                self.body, j, pb.POSITION_CONTROL, targetPosition=half, force=force,
                maxVelocity=speed, physicsClientId=self.client,
            )
