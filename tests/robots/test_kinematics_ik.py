"""Numpy FK matches PyBullet's; IK reaches sampled table poses inside the datasheet limits, or says why not."""

import numpy as np
import pybullet as pb
import pytest

from robots.config import load_robot_config
from robots.ik import IKFailure, solve_ik
from robots.kinematics import hand_transform, rot_x, rot_z, tcp_jacobian, tcp_transform, transform
from robots.model import MobilePanda
from robots.self_collision import apply_pair_filters, load_pair_lists


@pytest.fixture(scope="module")
def robot():
    client = pb.connect(pb.DIRECT)
    r = MobilePanda(client)
    apply_pair_filters(r, load_pair_lists())
    yield r
    pb.disconnect(client)


def test_numpy_fk_matches_pybullet(robot):
    rng = np.random.default_rng(3)
    lim = robot.config.arm
    for _ in range(50):
        q = rng.uniform(lim.position_min, lim.position_max)
        base = rng.uniform([-3, -3, -np.pi], [3, 3, np.pi])
        robot.set_arm(q)
        robot.set_base(base)
        np.testing.assert_allclose(robot.tcp_transform(), tcp_transform(q, base), atol=2e-6)
        np.testing.assert_allclose(robot.link_transform(robot.hand_link), hand_transform(q, base), atol=2e-6)


def test_jacobian_matches_finite_differences():
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.4, 1.6, -0.3])
    tcp, jac = tcp_jacobian(q)
    eps = 1e-6
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = eps
        moved = tcp_transform(q + dq)
        np.testing.assert_allclose((moved[:3, 3] - tcp[:3, 3]) / eps, jac[:3, k], atol=1e-5)


def _table_targets(rng, n):
    """Top-down TCP poses over a table in front of the base at the origin facing +x."""
    targets = []
    for _ in range(n):
        x, y, z = rng.uniform(0.4, 0.8), rng.uniform(-0.35, 0.35), 0.72 + rng.uniform(0.01, 0.25)
        yaw = rng.uniform(-np.pi, np.pi)
        targets.append(transform(rot_z(yaw) @ rot_x(np.pi), (x, y, z)))
    return targets


def test_ik_reaches_sampled_table_poses_within_limits():
    cfg = load_robot_config()
    rng = np.random.default_rng(11)
    base = (0.0, 0.0, 0.0)
    for target in _table_targets(rng, 25):
        sol = solve_ik(target, base, cfg.arm, rng=rng)
        assert cfg.arm.contains(sol.q, tol=0.0)
        reached = tcp_transform(sol.q, base)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3
        assert np.abs(reached[:3, :3] - target[:3, :3]).max() < 1e-2


def test_ik_solution_is_collision_free_when_asked(robot):
    cfg = robot.config
    rng = np.random.default_rng(5)
    target = transform(rot_x(np.pi), (0.55, 0.1, 0.78))

    def free(q):
        robot.set_arm(q)
        pb.performCollisionDetection(physicsClientId=robot.client)
        return not [p for p in pb.getContactPoints(robot.body, robot.body, physicsClientId=robot.client) if p[8] < 0]

    sol = solve_ik(target, (0, 0, 0), cfg.arm, is_valid=free, rng=rng)
    assert free(sol.q)


def test_ik_failures_say_why():
    cfg = load_robot_config()
    far = transform(rot_x(np.pi), (2.5, 0.0, 0.8))
    with pytest.raises(IKFailure, match="beyond the arm's") as exc:
        solve_ik(far, (0, 0, 0), cfg.arm)
    assert exc.value.reason == "out_of_reach"
    near = transform(rot_x(np.pi), (0.55, 0.0, 0.8))
    with pytest.raises(IKFailure, match="all collide") as exc:
        solve_ik(near, (0, 0, 0), cfg.arm, is_valid=lambda q: False, attempts=3)
    assert exc.value.reason == "collision"
    # inside the reach sphere but pointing the hand back into the robot's own mount: no solution
    behind = transform(rot_x(0.0), (0.20, 0.0, 0.60))
    with pytest.raises(IKFailure) as exc:
        solve_ik(behind, (0, 0, 0), cfg.arm, attempts=4)
    assert exc.value.reason in ("no_convergence", "out_of_reach")


def test_jacobian_in_a_root_frame_is_the_rotated_local_one():
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.4, 1.6, -0.3])
    root = transform(rot_z(0.7), (1.0, -2.0, 0.5))
    tcp, jac = tcp_jacobian(q)
    tcp_w, jac_w = tcp_jacobian(q, root)
    np.testing.assert_allclose(tcp_w, root @ tcp, atol=1e-12)
    np.testing.assert_allclose(jac_w[:3], root[:3, :3] @ jac[:3], atol=1e-12)
    np.testing.assert_allclose(jac_w[3:], root[:3, :3] @ jac[3:], atol=1e-12)


def test_rotation_error_rotates_current_onto_target_also_near_half_turns():
    from robots.kinematics import rotation_error

    def axis_angle(v):
        angle = np.linalg.norm(v)
        k = v / angle
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx

    current = rot_z(0.4) @ rot_x(1.1)
    for v in (np.array([0.2, -0.3, 0.5]), np.array([0.0, np.pi - 1e-8, 0.0]), np.array([1e-10, 0.0, 0.0])):
        err = rotation_error(current, axis_angle(v) @ current)
        np.testing.assert_allclose(axis_angle(err) @ current if np.linalg.norm(err) > 0 else current,
                                   axis_angle(v) @ current, atol=1e-6)


def test_a_stalled_descent_stops_early_with_the_same_best_error(monkeypatch):
    """A target the hand cannot reach from here (pointing back into the mount): the descent gives up
    after the stall window instead of running all iterations, and reports the same best error."""
    import robots.ik as ik

    cfg = load_robot_config()
    behind = transform(rot_x(0.0), (0.20, 0.0, 0.60))
    calls = []
    real_chain = ik.chain
    monkeypatch.setattr(ik, "chain", lambda q: calls.append(1) or real_chain(q))
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    _, pe, _ = ik._solve_once(q0, behind, cfg.arm, iterations=150, position_tol=5e-4, orientation_tol=5e-3)
    stopped = len(calls)
    monkeypatch.setattr(ik, "STALL_WINDOW", 10_000)
    calls.clear()
    _, pe_full, _ = ik._solve_once(q0, behind, cfg.arm, iterations=150, position_tol=5e-4, orientation_tol=5e-3)
    assert pe > 5e-4 and len(calls) == 150
    assert stopped < 100
    assert pe == pytest.approx(pe_full, rel=0.05)


def test_a_seed_that_is_home_is_not_descended_from_twice():
    """The starts are the seeds, then home: a home seed would repeat the home descent exactly (the
    pick's pre-grasp IK is seeded with home; 1,049 failed descents in a 15-object run)."""
    cfg = load_robot_config()
    home = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    near = transform(rot_x(np.pi), (0.55, 0.0, 0.8))
    tried = []
    with pytest.raises(IKFailure, match="all collide"):
        solve_ik(near, (0, 0, 0), cfg.arm, seeds=[home], is_valid=lambda q: tried.append(q.copy()) or False, attempts=8)
    assert len(tried) >= 2  # home once, then the random restarts that converged
    assert all(not np.allclose(a, b, atol=1e-6) for k, a in enumerate(tried) for b in tried[:k])
