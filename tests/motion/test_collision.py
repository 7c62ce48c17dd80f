"""PyBullet validity checks: broadphase and per-pair agree; held objects; plans around a box."""

import numpy as np
import pybullet as pb
import pytest

from robots.config import arm_limits
from robots.kinematics import quat_to_matrix
from tamp.motion.collision import PAIRWISE, Attachment, CollisionChecker, attachment_offset
from tamp.motion.planning import first_invalid_on_path, plan_joint_path, seed_planners
from tamp.motion.timing import time_blended

LIM = arm_limits()
BOUNDS = (LIM.position_min, LIM.position_max)
LEFT_OF_BOX = np.array([1.0, 0.6, 0.0, -1.2, 0.0, 1.8, 0.785])
RIGHT_OF_BOX = np.array([-1.0, 0.6, 0.0, -1.2, 0.0, 1.8, 0.785])
INTO_BOX = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 1.8, 0.785])


def test_broadphase_and_pairwise_agree_on_random_states(panda_box):
    fast, slow = panda_box.checker(), panda_box.checker(method=PAIRWISE)
    rng = np.random.default_rng(3)
    qs = rng.uniform(LIM.position_min, LIM.position_max, (300, 7))
    a = np.array([fast(q) for q in qs])
    b = np.array([slow(q) for q in qs])
    assert np.array_equal(a, b)
    assert 20 < a.sum() < 290  # both free and colliding states were compared
    assert fast.checks == slow.checks == 300


def test_box_and_self_collisions_are_found(panda_box):
    check = panda_box.checker()
    assert check(panda_box.ready) and check(LEFT_OF_BOX) and check(RIGHT_OF_BOX)
    assert not check(INTO_BOX)
    folded = np.array([0.0, -1.7, 0.0, -3.0, 0.0, 0.0, 0.0])  # the hand folded down into the base
    assert not check(folded) and not panda_box.checker(method=PAIRWISE)(folded)
    assert panda_box.checker(self_pairs=())(folded)  # it is a self-collision, not a world one


def _stick(panda_box):
    c = panda_box.client
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.015, 0.015, 0.1], physicsClientId=c)
    return pb.createMultiBody(0.1, shape, physicsClientId=c)


def _hold(panda_box, held: int) -> Attachment:
    """The stick held at its top end between the fingers, pointing out of the hand, at the ready pose."""
    c, robot = panda_box.client, panda_box.robot
    panda_box.checker().set_state(panda_box.ready)
    tcp = pb.getLinkState(robot, panda_box.tcp, computeForwardKinematics=True, physicsClientId=c)
    axis = quat_to_matrix(tcp[5])[:, 2]
    pb.resetBasePositionAndOrientation(held, (np.array(tcp[4]) + 0.09 * axis).tolist(), tcp[5], physicsClientId=c)
    return Attachment(held, panda_box.tcp, attachment_offset(c, robot, panda_box.tcp, held),
                      frozenset({panda_box.hand, *panda_box.fingers}))


def test_held_object_collides_but_may_touch_the_gripper(panda_box):
    c = panda_box.client
    held = _stick(panda_box)
    try:
        att = _hold(panda_box, held)
        carrying, lone = panda_box.checker(attachments=[att]), panda_box.checker()
        slow = carrying.with_method(PAIRWISE)
        assert carrying(panda_box.ready) and slow(panda_box.ready)  # touching its own gripper is fine
        # the hand 12 cm above the box top: the robot is free, the stick reaches into the box
        above = panda_box.fk(panda_box.ready)
        above[:3, 3] = (0.6, 0.0, 0.5 + 0.12)
        q = panda_box.ik(above, panda_box.ready)
        assert q is not None and lone(q)
        assert not carrying(q) and not slow(q)
        sweep = np.linspace(panda_box.ready, q, 30)
        assert [carrying(x) for x in sweep] == [slow(x) for x in sweep]
        lifted = panda_box.checker(attachments=[att], allowed=[(held, panda_box.box)])
        assert lifted(q)  # allowing (held, box) contacts frees that state
    finally:
        pb.removeBody(held, physicsClientId=c)


def test_held_clearance_follows_a_gap_body_that_moves_between_checks(panda_box):
    """One checker asked again after a gap body moved answers for where it is now: the boxes of the
    gap bodies are kept between checks only while their poses stay the same."""
    c, box = panda_box.client, panda_box.box
    held = _stick(panda_box)
    start = pb.getBasePositionAndOrientation(box, physicsClientId=c)
    try:
        att = _hold(panda_box, held)
        above = panda_box.fk(panda_box.ready)
        above[:3, 3] = (0.6, 0.0, 0.5 + 0.12)  # the stick reaches 7 cm into the box
        q = panda_box.ik(above, panda_box.ready)
        assert q is not None
        near = [0.6, 0.0, 0.25 - 0.09]  # the box 9 cm lower: the stick's tip ~2 cm above its top
        far = [0.6, 0.0, 0.0]  # 16 cm lower still: out of the gap
        check = panda_box.checker(attachments=[att], held_clearance=0.05, gap_bodies=[box])
        bare = panda_box.checker(attachments=[att])
        boxes = check._gap_body_boxes()
        assert check._gap_body_boxes() is boxes  # nothing moved: the boxes are kept
        for where in (far, near, far, near):
            pb.resetBasePositionAndOrientation(box, where, start[1], physicsClientId=c)
            gap = min(p[8] for p in pb.getClosestPoints(held, box, 1.0, physicsClientId=c))
            assert bare(q) and gap > 0.0
            assert check(q) == (gap > 0.05) == (where is far)
            assert ((held, box) in check.held_gaps()) == (where is near)
    finally:
        pb.resetBasePositionAndOrientation(box, *start, physicsClientId=c)
        pb.removeBody(held, physicsClientId=c)


def test_a_gap_body_with_a_moving_joint_is_refused(panda_box):
    check = panda_box.checker(attachments=[], held_clearance=0.05, gap_bodies=[panda_box.box])
    assert check._gap_body_boxes().shape == (1, 2, 3)
    c = panda_box.client
    with pytest.raises(ValueError, match="moving joint"):
        CollisionChecker(c, panda_box.box, [], [panda_box.robot], held_clearance=0.05, gap_bodies=[panda_box.robot])


def test_plan_around_the_box_is_collision_free_when_rechecked_densely(panda_box):
    seed_planners(2024)
    plan_check = panda_box.checker(clearance=0.01)
    dense_check = panda_box.checker(method=PAIRWISE)
    assert first_invalid_on_path(np.stack([LEFT_OF_BOX, RIGHT_OF_BOX]), dense_check, 0.01) is not None
    res = plan_joint_path(LEFT_OF_BOX, RIGHT_OF_BOX, plan_check, BOUNDS, time_limit=2.0, resolution=0.02)
    assert not res.stats.straight_line
    assert first_invalid_on_path(res.waypoints, dense_check, 0.002) is None
    traj = time_blended(res.waypoints, LIM, is_valid=plan_check, resolution=0.02)
    assert all(dense_check(q) for q in traj.q[::5])


@pytest.mark.parametrize("clearance", [0.0, 0.02, 0.05])
def test_clearance_counts_near_misses_as_collisions(panda_box, clearance):
    q = LEFT_OF_BOX.copy()
    for _ in range(100):  # turn joint 1 towards the box until one more step would touch it
        nxt = q - [0.01, 0, 0, 0, 0, 0, 0]
        if not panda_box.checker()(nxt):
            break
        q = nxt
    panda_box.checker().set_state(q)
    gap = min(p[8] for p in pb.getClosestPoints(panda_box.robot, panda_box.box, 1.0,
                                                physicsClientId=panda_box.client))
    assert 0 <= gap < 0.05
    for method in ("broadphase", PAIRWISE):
        assert panda_box.checker(clearance=clearance, method=method)(q) == (gap >= clearance)
