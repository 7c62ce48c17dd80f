"""Straight-line Cartesian motions (approach, retreat) through IK, checked densely.

The tool moves on the straight line from its current pose to a target pose (position linear,
orientation slerp). Every few millimetres an IK solution seeded with the previous one is taken;
jumps, unreachable poses and collisions are explicit failures. The dense IK points are then
reduced to the few joint-space waypoints whose straight joint interpolation keeps the tool within
a tolerance of the Cartesian line, and every kept segment is re-checked for collisions.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from tamp.motion.planning import (
    InvalidStartError,
    IsValid,
    NoPathError,
    PlannedPath,
    PlanStats,
    UnreachablePoseError,
    clamp_start,
    first_invalid_on_path,
    reduce_waypoints,
)

ForwardKinematics = Callable[[np.ndarray], np.ndarray]  # q -> 4x4 tool pose
InverseKinematics = Callable[[np.ndarray, np.ndarray], "np.ndarray | None"]  # (4x4 pose, seed q) -> q


def _rotation_log(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix."""
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = math.acos(cos)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    if math.pi - angle < 1e-6:
        w, vecs = np.linalg.eigh(0.5 * (r + r.T))
        return angle * vecs[:, int(np.argmax(w))]
    return angle * v / (2.0 * math.sin(angle))


def _rotation_exp(w: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def interpolate_pose(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """The pose a fraction ``s`` of the way from ``a`` to ``b`` (linear position, slerp rotation)."""
    out = np.eye(4)
    out[:3, 3] = (1 - s) * a[:3, 3] + s * b[:3, 3]
    out[:3, :3] = a[:3, :3] @ _rotation_exp(s * _rotation_log(a[:3, :3].T @ b[:3, :3]))
    return out


def pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(position error in m, rotation error in rad) between two poses."""
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(np.linalg.norm(_rotation_log(a[:3, :3].T @ b[:3, :3])))


def line_check(start: np.ndarray, target: np.ndarray, fk: ForwardKinematics, tolerance: float = 0.002,
               rot_tolerance: float = 0.02) -> Callable[[np.ndarray], bool]:
    """Whether the tool at ``q`` is within ``tolerance`` / ``rot_tolerance`` of the straight line
    from pose ``start`` to ``target``: compared with the line's pose at the fraction its position
    projects to (the rotation's fraction for a turn on the spot)."""
    p0, p1 = start[:3, 3], target[:3, 3]
    d = p1 - p0
    length_sq = float(d @ d)
    turn = pose_error(start, target)[1]
    r0 = start[:3, :3]

    def on_line(q: np.ndarray) -> bool:
        pose = fk(q)
        if length_sq > 1e-12:
            u = float(np.clip((pose[:3, 3] - p0) @ d / length_sq, 0.0, 1.0))
        else:
            u = float(np.clip(pose_error(start, pose)[1] / turn, 0.0, 1.0)) if turn > 1e-12 else 0.0
        if turn <= 1e-12:  # the usual line: the orientation stays the start's (no slerp needed)
            cos = (float(np.sum(r0 * pose[:3, :3])) - 1.0) / 2.0  # trace(r0^T r)
            pos_err = float(np.linalg.norm(pose[:3, 3] - (p0 + u * d)))
            rot_err = math.acos(min(1.0, max(-1.0, cos)))
        else:
            pos_err, rot_err = pose_error(pose, interpolate_pose(start, target, u))
        return pos_err <= tolerance and rot_err <= rot_tolerance

    return on_line


def _reduce(dense: np.ndarray, poses: list[np.ndarray], fk: ForwardKinematics, check: IsValid,
            tolerance: float, rot_tolerance: float, resolution: float) -> list[int]:
    """Indices of the dense IK points to keep (Douglas-Peucker in joint space, judged in task space)."""

    def segment_ok(a: int, b: int) -> tuple[bool, int]:
        worst, worst_k = 0.0, (a + b) // 2
        for k in range(a + 1, b):
            u = (k - a) / (b - a)
            q = (1 - u) * dense[a] + u * dense[b]
            pos_err, rot_err = pose_error(fk(q), poses[k])
            err = max(pos_err / tolerance, rot_err / rot_tolerance)
            if err > worst:
                worst, worst_k = err, k
        if worst > 1.0:
            return False, worst_k
        ok = first_invalid_on_path(dense[[a, b]], check, resolution) is None
        return ok, worst_k

    return reduce_waypoints(len(dense), segment_ok)


def _ik_bisect(ik: InverseKinematics, a: np.ndarray, b: np.ndarray, seed: np.ndarray, max_joint_step: float,
               on_line, where: str, calls: list[int], depth: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    """IK solutions from pose ``a`` (solved, joints ``seed``) to pose ``b``.

    A joint change above ``max_joint_step`` is accepted only if the straight joint interpolation
    keeps the tool on the line (``on_line``); otherwise the step is halved (up to ``depth`` times).
    """
    q = ik(b, seed)
    if q is None:
        raise UnreachablePoseError(f"no IK solution {where}", 1, calls[0])
    q = np.asarray(q, dtype=float)
    jump = float(np.max(np.abs(q - seed)))
    if jump <= max_joint_step or on_line(seed, q, a, b):
        return [(q, b)]
    if depth == 0:
        raise UnreachablePoseError(
            f"IK jumps {jump:.3f} rad {where} and the tool would leave the line (limit {max_joint_step:.3g} rad)",
            1, calls[0])
    mid = interpolate_pose(a, b, 0.5)
    first = _ik_bisect(ik, a, mid, seed, max_joint_step / 2, on_line, where, calls, depth - 1)
    return first + _ik_bisect(ik, mid, b, first[-1][0], max_joint_step / 2, on_line, where, calls, depth - 1)


def cartesian_path(
    q_start: np.ndarray,
    target: np.ndarray,
    fk: ForwardKinematics,
    ik: InverseKinematics,
    is_valid: IsValid,
    bounds: tuple[np.ndarray, np.ndarray],
    step: float = 0.01,
    rot_step: float = 0.05,
    max_joint_step: float = 0.15,
    tolerance: float = 0.002,
    rot_tolerance: float = 0.02,
    resolution: float = 0.02,
) -> PlannedPath:
    """Joint waypoints that move the tool on a straight line from ``fk(q_start)`` to ``target``.

    ``step``/``rot_step``: IK spacing (m, rad); ``max_joint_step``: the largest joint change (rad)
    allowed between neighbouring IK points before the motion counts as discontinuous;
    ``tolerance``/``rot_tolerance``: how far the tool may leave the line between kept waypoints.
    Raises InvalidStartError, UnreachablePoseError (no IK or a jump) or NoPathError (blocked).
    """
    low, high = (np.asarray(b, dtype=float) for b in bounds)
    q0 = clamp_start(np.asarray(q_start, dtype=float), low, high)
    calls = [0]

    def check(q: np.ndarray) -> bool:
        calls[0] += 1
        return bool(np.all(q >= low) and np.all(q <= high) and is_valid(q))

    if not check(q0):
        raise InvalidStartError(f"start {np.round(q0, 4).tolist()} is outside the bounds or in collision")
    start_pose = fk(q0)
    dist, angle = pose_error(start_pose, target)
    n = max(1, math.ceil(max(dist / step, angle / rot_step)))
    poses = [interpolate_pose(start_pose, target, k / n) for k in range(n + 1)]
    def on_line(qa: np.ndarray, qb: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> bool:
        for u in (0.25, 0.5, 0.75):
            pos_err, rot_err = pose_error(fk((1 - u) * qa + u * qb), interpolate_pose(pa, pb, u))
            if pos_err > tolerance or rot_err > rot_tolerance:
                return False
        return True

    dense, dense_poses = [q0], [start_pose]
    for k in range(1, n + 1):
        where = f"{k / n:.0%} of the way ({dist:.3f} m, {angle:.3f} rad in all)"
        # a jump is retried with the step halved (up to 3 times): near a singularity joints move fast
        # but continuously, while a jump to another IK branch stays a jump however small the step
        for q, pose in _ik_bisect(ik, poses[k - 1], poses[k], dense[-1], max_joint_step, on_line, where, calls):
            if first_invalid_on_path(np.stack([dense[-1], q]), check, resolution) is not None:
                raise NoPathError(f"the straight Cartesian line is blocked {where}", 1, calls[0])
            dense.append(q)
            dense_poses.append(pose)
    poses = dense_poses
    dense_arr = np.array(dense)
    keep = _reduce(dense_arr, poses, fk, check, tolerance, rot_tolerance, resolution)
    return PlannedPath(dense_arr[keep], PlanStats("cartesian", True, attempts=1, checks=calls[0]), dense_arr)
