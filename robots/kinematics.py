"""Forward kinematics and the geometric Jacobian of the mobile Panda, in pure numpy.

Joint origins are the pybullet_data URDF's (Franka's modified-DH values); the TCP is
``panda_grasptarget`` (hand + 0.105 m along its z axis, between the finger pads). Poses are
4x4 homogeneous matrices. ``tests/robots`` checks these against PyBullet's own FK.

Also the one home of the pose, quaternion and angle helpers every layer uses (rotations, 4x4
poses, PyBullet (x, y, z, w) quaternions, yaw about z, :func:`wrap_angle`).
"""

from __future__ import annotations

import math

import numpy as np

DECK_SIZE = (0.60, 0.50, 0.68)  # x (forward), y, z extent of the deck box [m]
DECK_BOTTOM = 0.02  # ground clearance [m]
MOUNT_PLATE = (0.11, 0.02)  # radius, height of the mount plate under panda_link0 [m]
MOUNT_XYZ = (0.20, 0.0, DECK_BOTTOM + DECK_SIZE[2] + MOUNT_PLATE[1])  # panda_link0 in the base frame
FLANGE_Z = 0.107
HAND_YAW = -np.pi / 4
TCP_Z = 0.105  # panda_grasptarget in the hand frame
FINGER_Z = 0.0584  # finger joints in the hand frame
FINGERTIP_Z = FINGER_Z + 0.0538  # fingertip in the hand frame (collision mesh extent)

# (xyz, rpy) of each arm joint's origin in its parent link frame (URDF panda_joint1..7)
_ARM_ORIGINS = (
    ((0.0, 0.0, 0.333), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (-np.pi / 2, 0.0, 0.0)),
    ((0.0, -0.316, 0.0), (np.pi / 2, 0.0, 0.0)),
    ((0.0825, 0.0, 0.0), (np.pi / 2, 0.0, 0.0)),
    ((-0.0825, 0.384, 0.0), (-np.pi / 2, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (np.pi / 2, 0.0, 0.0)),
    ((0.088, 0.0, 0.0), (np.pi / 2, 0.0, 0.0)),
)


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def wrap_angle(a):
    """``a`` [rad] (a number or an array) as the equivalent angle in [-pi, pi]: the IEEE remainder by
    2 pi, exact, so an angle already in range comes back unchanged."""
    if np.ndim(a) == 0:
        return math.remainder(float(a), 2 * math.pi)
    arr = np.asarray(a, dtype=float)
    return np.array([math.remainder(v, 2 * math.pi) for v in arr.ravel().tolist()]).reshape(arr.shape)


def yaw_of(pose: np.ndarray) -> float:
    """Rotation about z [rad] of a 4x4 pose or a 3x3 rotation (its x axis's heading)."""
    return float(np.arctan2(pose[1, 0], pose[0, 0]))


def transform(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 pose from a 3x3 rotation and a translation."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def _origin(xyz, rpy) -> np.ndarray:
    # URDF rpy is fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll); ours have pitch = yaw = 0
    return transform(rot_x(rpy[0]), xyz)


_ORIGIN_T = tuple(_origin(xyz, rpy) for xyz, rpy in _ARM_ORIGINS)
_FLANGE_TO_TCP = transform(rot_z(HAND_YAW), (0.0, 0.0, FLANGE_Z)) @ transform(None, (0.0, 0.0, TCP_Z))
_FLANGE_TO_HAND = transform(rot_z(HAND_YAW), (0.0, 0.0, FLANGE_Z))
# the chain in scalars: each origin is a translation then a roll of 0 or +-pi/2 (the URDF's)
_CHAIN = tuple((tuple(float(v) for v in xyz), int(round(2 * rpy[0] / np.pi))) for xyz, rpy in _ARM_ORIGINS)
if any(abs(rpy[0] - roll * np.pi / 2) > 1e-12 or rpy[1] or rpy[2] for (_, roll), (_, rpy) in zip(_CHAIN, _ARM_ORIGINS, strict=True)):
    raise AssertionError("robots.kinematics: the scalar chain assumes rolls of 0 or +-pi/2 only")
_TCP_OFFSET = FLANGE_Z + TCP_Z  # along the flange's z axis
_HAND_C, _HAND_S = float(np.cos(HAND_YAW)), float(np.sin(HAND_YAW))


def chain(q) -> tuple[list[tuple[float, ...]], list[tuple[float, float, float]]]:
    """Rotations (row-major 9-tuples) and origins of panda_link1..7 and the TCP in the link0 frame.

    Plain Python floats: for one 7-joint chain this is several times faster than 4x4 numpy
    products (the IK loop evaluates it hundreds of thousands of times per run).
    """
    q = q.tolist() if isinstance(q, np.ndarray) else q
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = py = pz = 0.0
    rots, origins = [], []
    for k in range(7):
        (tx, ty, tz), roll = _CHAIN[k]
        px += r00 * tx + r01 * ty + r02 * tz
        py += r10 * tx + r11 * ty + r12 * tz
        pz += r20 * tx + r21 * ty + r22 * tz
        if roll == 1:  # R @ Rx(pi/2): columns (c0, c2, -c1)
            r01, r02, r11, r12, r21, r22 = r02, -r01, r12, -r11, r22, -r21
        elif roll == -1:  # R @ Rx(-pi/2): columns (c0, -c2, c1)
            r01, r02, r11, r12, r21, r22 = -r02, r01, -r12, r11, -r22, r21
        c, s = math.cos(q[k]), math.sin(q[k])  # R @ Rz(q): c0' = c c0 + s c1, c1' = -s c0 + c c1
        r00, r01 = c * r00 + s * r01, c * r01 - s * r00
        r10, r11 = c * r10 + s * r11, c * r11 - s * r10
        r20, r21 = c * r20 + s * r21, c * r21 - s * r20
        rots.append((r00, r01, r02, r10, r11, r12, r20, r21, r22))
        origins.append((px, py, pz))
    c, s = _HAND_C, _HAND_S
    rots.append((c * r00 + s * r01, c * r01 - s * r00, r02, c * r10 + s * r11, c * r11 - s * r10, r12,
                 c * r20 + s * r21, c * r21 - s * r20, r22))
    origins.append((px + _TCP_OFFSET * r02, py + _TCP_OFFSET * r12, pz + _TCP_OFFSET * r22))
    return rots, origins


def base_transform(base: np.ndarray | tuple[float, float, float]) -> np.ndarray:
    """World pose of the base frame for base = (x, y, yaw)."""
    x, y, yaw = (float(v) for v in base)
    return transform(rot_z(yaw), (x, y, 0.0))


def arm_base_transform(base: np.ndarray | tuple[float, float, float]) -> np.ndarray:
    """World pose of panda_link0 for base = (x, y, yaw)."""
    return base_transform(base) @ transform(None, MOUNT_XYZ)


def shoulder_distance(base, xy) -> float:
    """Horizontal distance from the arm's mount (panda_link0) at ``base`` = (x, y, yaw) to ``xy``:
    how far the arm must reach to a point on a surface."""
    c, s = np.cos(base[2]), np.sin(base[2])
    mx, my = MOUNT_XYZ[0], MOUNT_XYZ[1]
    sx, sy = base[0] + c * mx - s * my, base[1] + s * mx + c * my
    return float(np.hypot(sx - float(xy[0]), sy - float(xy[1])))


def joint_frames(q: np.ndarray, root: np.ndarray | None = None) -> list[np.ndarray]:
    """Poses of panda_link1..7 (after each joint's rotation) and the TCP, relative to ``root``."""
    rots, origins = chain(q)
    frames = np.zeros((8, 4, 4))
    frames[:, :3, :3] = np.asarray(rots).reshape(8, 3, 3)
    frames[:, :3, 3] = origins
    frames[:, 3, 3] = 1.0
    if root is not None:
        frames = np.asarray(root, dtype=float) @ frames
    return list(frames)


def tcp_transform(q: np.ndarray, base=None) -> np.ndarray:
    """World (or link0 frame, when ``base`` is None) pose of the TCP for arm configuration ``q``."""
    root = None if base is None else arm_base_transform(base)
    return joint_frames(q, root)[-1]


def hand_transform(q: np.ndarray, base=None) -> np.ndarray:
    """World (or link0) pose of the panda_hand frame."""
    root = None if base is None else arm_base_transform(base)
    return joint_frames(q, root)[6] @ _FLANGE_TO_HAND


def jacobian_rows(rots, origins) -> list[list[float]]:
    """The 6x7 geometric Jacobian [linear; angular] of a :func:`chain` as six lists (link0 frame)."""
    tx, ty, tz = origins[7]
    lin_x, lin_y, lin_z, ang_x, ang_y, ang_z = [], [], [], [], [], []
    for k in range(7):  # column k: z_k x (tcp - o_k), z_k
        r, o = rots[k], origins[k]
        zx, zy, zz = r[2], r[5], r[8]
        rx, ry, rz = tx - o[0], ty - o[1], tz - o[2]
        lin_x.append(zy * rz - zz * ry)
        lin_y.append(zz * rx - zx * rz)
        lin_z.append(zx * ry - zy * rx)
        ang_x.append(zx)
        ang_y.append(zy)
        ang_z.append(zz)
    return [lin_x, lin_y, lin_z, ang_x, ang_y, ang_z]


def tcp_jacobian(q: np.ndarray, root: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(TCP pose, 6x7 geometric Jacobian [linear; angular]) in the ``root`` frame."""
    rots, origins = chain(q)
    jac = np.array(jacobian_rows(rots, origins))
    r, (tx, ty, tz) = rots[7], origins[7]
    tcp = np.array([[r[0], r[1], r[2], tx], [r[3], r[4], r[5], ty], [r[6], r[7], r[8], tz], [0.0, 0.0, 0.0, 1.0]])
    if root is not None:
        root = np.asarray(root, dtype=float)
        tcp = root @ tcp
        jac = np.vstack([root[:3, :3] @ jac[:3], root[:3, :3] @ jac[3:]])
    return tcp, jac


def rotation_error_flat(current, target) -> tuple[float, float, float]:
    """:func:`rotation_error` on row-major 9-sequences of floats (the IK loop's form)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = current
    t0, t1, t2, t3, t4, t5, t6, t7, t8 = target
    # r = target @ current.T
    r00, r01, r02 = t0 * c0 + t1 * c1 + t2 * c2, t0 * c3 + t1 * c4 + t2 * c5, t0 * c6 + t1 * c7 + t2 * c8
    r10, r11, r12 = t3 * c0 + t4 * c1 + t5 * c2, t3 * c3 + t4 * c4 + t5 * c5, t3 * c6 + t4 * c7 + t5 * c8
    r20, r21, r22 = t6 * c0 + t7 * c1 + t8 * c2, t6 * c3 + t7 * c4 + t8 * c5, t6 * c6 + t7 * c7 + t8 * c8
    angle = math.acos(min(1.0, max(-1.0, (r00 + r11 + r22 - 1.0) / 2.0)))
    vx, vy, vz = r21 - r12, r02 - r20, r10 - r01
    if angle < 1e-9:
        return 0.5 * vx, 0.5 * vy, 0.5 * vz
    if math.pi - angle < 1e-6:
        # near 180 degrees: axis from the symmetric part
        r = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
        axis = [math.sqrt(max((r[i][i] + 1.0) / 2.0, 0.0)) for i in range(3)]
        k = max(range(3), key=lambda i: axis[i])
        axis[k] = axis[k] if axis[k] > 0 else 1.0
        for j in range(3):
            if j != k:
                axis[j] = math.copysign(axis[j], r[k][j] + r[j][k])
        n = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
        return angle * axis[0] / n, angle * axis[1] / n, angle * axis[2] / n
    f = angle / (2.0 * math.sin(angle))
    return f * vx, f * vy, f * vz


def rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world frame) rotating ``current`` onto ``target`` (3x3 matrices)."""
    return np.array(rotation_error_flat(np.asarray(current, dtype=float).ravel().tolist(),
                                        np.asarray(target, dtype=float).ravel().tolist()))


def quat_to_matrix(quat) -> np.ndarray:
    """3x3 rotation from a PyBullet (x, y, z, w) quaternion."""
    x, y, z, w = (float(v) for v in quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(m: np.ndarray) -> tuple[float, float, float, float]:
    """PyBullet (x, y, z, w) quaternion of a 3x3 rotation (w >= 0)."""
    m = np.asarray(m, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    q = np.array(q)
    q /= np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return tuple(float(v) for v in q)


def yaw_to_quat(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) quaternion of a turn by ``yaw`` about z, continuous in ``yaw`` (no w >= 0 flip, so
    :func:`quat_to_yaw` gives back any yaw in (-2 pi, 2 pi])."""
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def quat_to_yaw(quat) -> float:
    """The yaw of a quaternion about z written by :func:`yaw_to_quat` (x, y, z, w)."""
    return 2.0 * math.atan2(float(quat[2]), float(quat[3]))


def pose_to_matrix(position, quat) -> np.ndarray:
    """4x4 pose from a position and a PyBullet quaternion."""
    return transform(quat_to_matrix(quat), position)


def compose_poses(position, quat, offset_position, offset_quat):
    """(position, quaternion) of pose ``offset`` expressed in the frame at (``position``, ``quat``):
    the product of the two poses in scalar floats (PyBullet's multiplyTransforms rounds to ~1e-6)."""
    x1, y1, z1, w1 = (float(v) for v in quat)
    x2, y2, z2, w2 = (float(v) for v in offset_quat)
    px, py, pz = (float(v) for v in offset_position)
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x1, y1, z1)
    cx, cy, cz = y1 * pz - z1 * py, z1 * px - x1 * pz, x1 * py - y1 * px
    dx, dy, dz = y1 * cz - z1 * cy, z1 * cx - x1 * cz, x1 * cy - y1 * cx
    pos = (float(position[0]) + px + 2.0 * (w1 * cx + dx), float(position[1]) + py + 2.0 * (w1 * cy + dy),
           float(position[2]) + pz + 2.0 * (w1 * cz + dz))
    orn = (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
           w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    return pos, orn


def matrix_to_pose(t: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """(position, quaternion) of a 4x4 pose."""
    return tuple(float(v) for v in t[:3, 3]), matrix_to_quat(t[:3, :3])
