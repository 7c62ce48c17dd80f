"""The one collision checker on the simulator world: is_valid callables and the named queries agree,
by both methods, on free and colliding states, held objects included."""

import numpy as np
import pytest

from robots.config import arm_limits
from scenes.layout_sim import scene_from_categories
from tamp.motion.planning import first_invalid_on_path, plan_joint_path, seed_planners
from tamp.motion.world_adapter import collisions, is_collision_free, world_checker


@pytest.fixture(scope="module")
def world():
    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    w = World(generate_sim_scene(8, 3, 4))
    yield w
    w.close()


def _named_query(world, group="arm"):
    """``is_valid`` from the named query (the same checker, built per call)."""
    return lambda q: is_collision_free(world, **{group: q})


def test_checkers_and_the_named_query_agree_on_random_states(world):
    lim = arm_limits()
    states = np.random.default_rng(5).uniform(lim.position_min, lim.position_max, (120, 7))
    checks = [_named_query(world), world_checker(world), world_checker(world, method="pairwise")]
    answers = np.array([[c(q) for q in states] for c in checks])
    assert (answers == answers[0]).all()
    assert 5 < answers[0].sum() < 115
    for q in states[:60]:  # the same colliding pairs by name, one pass or per pair
        fast = {(c.a, c.b) for c in collisions(world, arm=q)}
        assert fast == {(c.a, c.b) for c in collisions(world, arm=q, method="pairwise")}
    world.set_robot(arm=world.config.home)
    assert is_collision_free(world)
    # drive the deck into the table: the base collides with it
    bad = world.robot.base_pose() + np.array([0.0, 0.3, 0.0])
    found = {(c.a, c.b) for c in collisions(world, base=bad)}
    assert ("robot:base_link", "table") in found and len(found) > 1
    assert not is_collision_free(world, base=bad, ignore=[("robot:base_link", "table")])  # the others remain
    assert is_collision_free(world, base=bad, ignore=sorted(found))
    world.reset()


def test_held_object_is_checked_and_stale_checkers_refuse(world):
    oid = sorted(world.objects)[0]
    home = world.config.home
    world.set_robot(arm=home)
    before = world_checker(world)
    pose = world.robot.tcp_transform()
    pose[2, 3] -= 0.05
    world.set_object_pose(oid, pose)  # put the object just under the hand and grab it
    world.attach(oid, riders=[])
    try:
        held = world_checker(world)
        with pytest.raises(RuntimeError, match="make a new world_checker"):
            before(home)
        assert held(home) and _named_query(world)(home)
        from robots.ik import solve_ik

        target = world.robot.tcp_transform()
        target[:3, 3] = (world.robot.base_pose()[0], -0.2, world.layout.table.height + 0.04)
        low = solve_ik(target, world.robot.base_pose(), world.config.arm, seeds=[home]).q
        # the hand stays 4 cm above the table, the object hanging 5 cm below the TCP does not
        assert not held(low) and not _named_query(world)(low)
        assert not world_checker(world, method="pairwise")(low)
        assert world_checker(world, allowed=[(oid, "table")])(low)
        world.detach()
        away = np.eye(4)
        away[:3, 3] = (5.0, 5.0, 0.0)
        world.set_object_pose(oid, away)
        assert world_checker(world)(low)  # without the object the robot itself is free there
    finally:
        if world.grasp is not None:
            world.detach()
        world.reset()


def test_plan_in_the_world_is_free_when_rechecked_by_the_world(world):
    seed_planners(99)
    lim = arm_limits()
    check, reference = world_checker(world, clearance=0.005), world_checker(world, method="pairwise")
    rng = np.random.default_rng(1)
    while True:
        a, b = rng.uniform(lim.position_min, lim.position_max, (2, 7))
        if check(a) and check(b) and first_invalid_on_path(np.stack([a, b]), check, 0.02) is not None:
            break
    res = plan_joint_path(a, b, check, (lim.position_min, lim.position_max), time_limit=2.0)
    assert first_invalid_on_path(res.waypoints, reference, 0.005) is None
    world.set_robot(arm=world.config.home)


def test_planned_motions_leave_the_robot_where_it_was(world):
    """Planning and the blend re-check move the robot through checked states; the pipeline puts it back."""
    from robots.config import base_limits
    from tamp.motion.pipeline import plan_timed_base_motion, plan_timed_joint_motion
    from tamp.motion.planning import InvalidGoalError

    seed_planners(7)
    lim = arm_limits()
    check = world_checker(world)
    rng = np.random.default_rng(3)
    while True:
        a, b = rng.uniform(lim.position_min, lim.position_max, (2, 7))
        if check(a) and check(b) and first_invalid_on_path(np.stack([a, b]), check, 0.02) is not None:
            break
    world.set_robot(arm=a)
    base0 = world.robot.base_pose()
    m = plan_timed_joint_motion(a, b, check, lim, time_limit=2.0)
    assert m.path.stats.checks > 2  # it did move the robot around
    np.testing.assert_array_equal(world.robot.arm_q(), a)
    with pytest.raises(InvalidGoalError):
        plan_timed_joint_motion(a, np.full(7, 9.0), check, lim)
    np.testing.assert_array_equal(world.robot.arm_q(), a)
    world.set_robot(arm=world.config.home)
    bcheck = world_checker(world, "base")
    goal = base0 + np.array([0.3, -0.2, 0.5])
    plan_timed_base_motion(base0, goal, bcheck, base_limits(), ((-5.0, 5.0), (-5.0, 5.0)))
    np.testing.assert_allclose(world.robot.base_pose(), base0, atol=1e-12)
    world.reset()


def test_held_objects_are_in_the_collision_model():
    from scenes.world import World
    from scenes.world_physics import settle

    with World(scene_from_categories(["cup"], 0, "held")) as world:
        settle(world, 0.05)
        cup = world.object_pose("cup_0")
        tcp = world.robot.tcp_transform()
        world.set_object_pose("cup_0", tcp @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.02], [0, 0, 0, 1.0]]))
        world.attach("cup_0", riders=[])
        assert is_collision_free(world)  # hand and fingers touching what they hold do not count
        q = world.robot.arm_q()
        hit = None
        for dq2 in np.linspace(0, 1.5, 80):  # lean forward until the held cup meets the table
            contacts = collisions(world, arm=q + np.array([0, dq2, 0, 0, 0, 0, 0]))
            if contacts:
                hit = contacts
                break
        assert hit is not None and any("cup_0" in (c.a, c.b) for c in hit)
        assert not is_collision_free(world, ignore=["floor"]) and is_collision_free(world, ignore=["cup_0"])
        world.detach()
        world.set_object_pose("cup_0", cup)
        world.set_robot(arm=q)
        assert is_collision_free(world)


@pytest.mark.parametrize("method", ["broadphase", "pairwise"])
def test_held_objects_keep_their_clearance_to_other_objects(world, method):
    """A held object may not pass within ``held_clearance`` of another object; one already that
    close when the checker is made may not get closer (other pairs still keep the full gap); the
    other method's copy keeps the rule; without the clearance touching-only counts."""
    import pybullet as pb

    held, other, third = sorted(world.objects)[:3]
    home = world.config.home
    world.set_robot(arm=home)
    pose = world.robot.tcp_transform()
    pose[2, 3] -= 0.05
    world.set_object_pose(held, pose)
    world.attach(held, riders=[])
    hb = world.objects[held].body

    def put(oid: str, gap: float, dx: float = 0.0) -> None:  # ``oid`` below the held object, ``gap`` m apart
        p = world.object_pose(held)
        p[0, 3] += dx
        p[2, 3] -= 0.5
        world.set_object_pose(oid, p)
        now = min(c[8] for c in pb.getClosestPoints(hb, world.objects[oid].body, 1.0, physicsClientId=world.client))
        p[2, 3] += now - gap
        world.set_object_pose(oid, p)

    try:
        put(third, 0.5, dx=0.6)
        put(other, 0.05)
        assert world_checker(world, method=method, held_clearance=0.015)(home)
        put(other, 0.008)
        far = world_checker(world, method=method, held_clearance=0.0)
        assert far(home)  # touching-only: free
        put(third, 0.02, dx=0.12)
        near = world_checker(world, method=method, held_clearance=0.015)  # made with ``other`` 8 mm away
        assert set(near.gap_start) == {(hb, world.objects[other].body)}
        assert near(home)  # as close as it started; ``third`` 20 mm away
        assert near.with_method("pairwise" if method == "broadphase" else "broadphase").gap_start == near.gap_start
        put(other, 0.012)
        assert near(home)  # farther away
        put(other, 0.004)
        assert not near(home) and near.contacts()  # closer than it started
        assert not near.with_method("pairwise" if method == "broadphase" else "broadphase")(home)
        put(other, 0.008)
        put(third, 0.008, dx=0.12)  # the other object 8 mm away: the full gap still holds for it
        assert not near(home)
        fresh = world_checker(world, method=method, held_clearance=0.015)  # both start that close
        assert fresh(home) and len(fresh.gap_start) == 2
    finally:
        world.detach()
        world.reset()


def test_held_gaps_see_every_link_of_a_compound(world):
    """The clearance's box pre-filter covers every link of a body: a compound of more than 16 parts
    spans two links. A held object brought within the gap of each such compound from 16 sides is
    found by held_gaps every time (the base link's box alone missed 3 of 64 here)."""
    import pybullet as pb

    from tamp.motion.collision import body_aabb

    cid, clearance = world.client, 0.008
    links = {b.body: range(-1, pb.getNumJoints(b.body, physicsClientId=cid)) for b in world.objects.values()}

    def gap(a: int, b: int) -> float:
        return min(c[8] for c in pb.getClosestPoints(a, b, 1.0, physicsClientId=cid))

    held = next(o for o in sorted(world.objects) if len(links[world.objects[o].body]) == 1)
    hb = world.objects[held].body
    world.set_robot(arm=world.config.home)
    grip = world.robot.tcp_transform()
    grip[2, 3] -= 0.05
    world.set_object_pose(held, grip)
    world.attach(held, riders=[])
    compounds = [o for o, b in world.objects.items() if len(links[b.body]) > 1]
    assert compounds, "the scene has no compound of more than 16 parts"
    found = within = 0
    try:
        for oid in compounds:
            tb, start = world.objects[oid].body, world.object_pose(oid)
            centre = body_aabb(cid, hb).mean(axis=0) - body_aabb(cid, tb).mean(axis=0)
            for angle in np.linspace(0.0, 2 * np.pi, 16, endpoint=False):
                side = np.array([np.cos(angle), np.sin(angle), 0.0])
                pose = start.copy()
                pose[:3, 3] += centre + 0.4 * side
                for _ in range(4):  # towards the held object until 5 mm apart
                    world.set_object_pose(oid, pose)
                    pose[:3, 3] -= (gap(hb, tb) - 0.005) * side
                world.set_object_pose(oid, pose)
                if gap(hb, tb) >= clearance:
                    continue
                within += 1
                found += (hb, tb) in world_checker(world, held_clearance=clearance).held_gaps()
            world.set_object_pose(oid, start)
        assert within >= 12 * len(compounds) and found == within, (found, within)  # the base link's box alone: 61 of 64
    finally:
        world.detach()
        world.reset()
