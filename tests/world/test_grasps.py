"""Per category: the pick skill finds a grasp whose fingers close on the object (physics) and lift it."""

import numpy as np
import pytest

from scenes.world_physics import settle
from tamp.catalogue import CATALOGUE
from tamp.execution.motion_steps import StepRunner
from tamp.grasps import grasps_for, place_on_object, stack_poses
from tamp.skills import Command, MotionPlanner, pick
from tamp.skills.candidates import LIFT

from .conftest import sim_scene


def test_every_category_has_grasps_with_approach_and_widths():
    for name in CATALOGUE:
        gs = grasps_for(name)
        assert gs, name
        for g in gs:
            assert np.allclose(np.linalg.norm(g.approach), 1.0)
            assert 0 < g.contact_width < g.width <= 0.08 + 1e-12
            pre = g.pregrasp_in_object()
            np.testing.assert_allclose(g.tcp_in_object[:3, 3] - pre[:3, 3], 0.08 * g.approach, atol=1e-12)


@pytest.fixture(scope="module")
def all_categories_world():
    from scenes.world import World

    world = World(sim_scene(sorted(CATALOGUE), seed=4))
    settle(world, 0.1)
    yield world
    world.close()


def _pick_and_lift(world, oid, **kw):
    """Plan a pick with the skill, execute it (the fingers close in physics), return (command, rise)."""
    before = world.object_pose(oid)
    cmd = pick(world, MotionPlanner(world), oid, **kw)
    assert isinstance(cmd, Command), cmd.message()
    runner = StepRunner(world)
    runner.execute(cmd)  # raises unless both fingers touch the object
    gripper = [s for s in runner.steps if s.kind == "gripper"]
    assert gripper and world.grasp is not None and world.grasp.object_id == oid
    assert world.robot.gripper_width() < cmd.grasp.width
    return cmd, world.object_pose(oid)[2, 3] - before[2, 3]


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_grasp_closes_on_the_object_and_lifts_it(all_categories_world, name):
    world = all_categories_world
    oid = f"{name}_0"
    snap = world.snapshot()
    try:
        cmd, rise = _pick_and_lift(world, oid)
        assert any(rise == pytest.approx(h, abs=0.01) for h in (LIFT, LIFT / 2)), (cmd.grasp.name, rise)
    finally:
        if world.grasp is not None:
            world.detach()
        world.restore(snap)


def test_unknown_object_is_a_clear_error(all_categories_world):
    with pytest.raises(KeyError, match="no object 'nope'"):
        all_categories_world.object_pose("nope")


def test_place_poses_centre_objects_with_clearance():
    lower = np.eye(4)
    lower[:3, 3] = (1.0, 2.0, 0.72)
    p = place_on_object(lower, 0.005)
    np.testing.assert_allclose(p[:3, 3], (1.0, 2.0, 0.72 + 0.006))
    chain = stack_poses(lower, ["tray", "plate", "cup"], lambda a, b: {"tray": 0.006, "plate": 0.005}[a])
    np.testing.assert_allclose([c[2, 3] for c in chain], [0.72, 0.726, 0.731])


ROUND = sorted(n for n, c in CATALOGUE.items() if c.shape in ("disc", "bowl", "pot", "cup"))


@pytest.mark.parametrize("name", ROUND)
def test_chord_pinch_closes_on_the_rim_and_lifts(all_categories_world, name):
    """Every round category's chord pinch is reachable, closes to contact on the rim, and lifts."""
    world = all_categories_world
    oid = f"{name}_0"
    snap = world.snapshot()
    try:
        cmd, rise = _pick_and_lift(world, oid, grasp_filter=lambda g: g.kind == "chord")
        assert cmd.grasp.kind == "chord"
        settle(world, 0.2)
        assert any(rise == pytest.approx(h, abs=0.01) for h in (LIFT, LIFT / 2)), rise
    finally:
        if world.grasp is not None:
            world.detach()
        world.restore(snap)


RIM = sorted(c for c in CATALOGUE if any(g.kind == "rim" for g in grasps_for(c)))


@pytest.mark.parametrize("name", RIM)
def test_rim_grasps_hold_the_object_where_the_grasp_model_says(make_world, name):
    """The fingers close on the wall's outer top edge and on its inner face at the fingertips'
    depth, so the object does not slide in the hand as they close (a plate slid 3.9 mm with the
    TCP at the wall top's centre and hit a large plate's well on the way down; a cup's rim between
    its lid tabs is the wall alone, 5 mm off a wall-and-tab model). Every other rim grasp of a dish
    is checked, every one of a cup or mug (its tab and wall-only grasps alternate)."""

    for g in [g for g in grasps_for(name) if g.kind == "rim"][::1 if name in ("cup", "mug") else 2]:
        world = make_world(sim_scene([name], seed=2))
        settle(world, 0.3)
        oid = f"{name}_0"
        cmd = pick(world, MotionPlanner(world), oid, grasp_filter=lambda x, n=g.name: x.name == n)
        assert isinstance(cmd, Command), cmd.message()
        StepRunner(world).execute(cmd)
        slid = (np.linalg.inv(world.grasp.tcp_to_object) @ np.linalg.inv(g.tcp_in_object))[:2, 3]
        assert np.linalg.norm(slid) < 0.001, (g.name, slid)
        world.close()


def test_a_mug_has_no_rim_grasp_over_its_handle():
    assert "rim_0" not in {g.name for g in grasps_for("mug")}
    assert {g.name for g in grasps_for("cup") if g.kind == "rim"} == {f"rim_{k}" for k in range(8)}


def test_finger_pad_gap_is_the_collision_pads_inset_from_the_width_reading(make_world):
    """Grasp.hold_width = contact + FINGER_PAD_GAP: at that reading the fingers' collision pads are
    exactly the contact width apart."""
    import pybullet as pb

    from tamp.grasps import FINGER_PAD_GAP

    world = make_world(sim_scene(["plate"], seed=2))
    robot = world.robot
    for width in (0.005, 0.02, 0.06):
        world.set_robot(gripper=width)
        pts = pb.getClosestPoints(robot.body, robot.body, 0.1, *robot.finger_links, physicsClientId=world.client)
        assert min(p[8] for p in pts) == pytest.approx(width - FINGER_PAD_GAP, abs=1e-4)
