"""Stack grasps of plates and bowls (chord pinches): clear of riders, inside larger dishes, carried intact."""

from pathlib import Path

import numpy as np
import pytest

from scenes.world_physics import close_gripper, settle
from tamp.execution.checks import rider_poses, stack_intact_records
from tamp.execution.motion_steps import StepRunner
from tamp.grasps import grasps_for, place_on_object
from tamp.motion.world_adapter import is_collision_free
from tamp.scene import load_scene
from tamp.skills import Command, MotionPlanner, drive, pick
from tamp.skills.command import Motion

from .conftest import sim_scene

DEMO_9 = Path(__file__).resolve().parents[2] / "scenes" / "builtin" / "demo_9.json"


def _grasp_config(cmd: Command):
    """(base, arm at the grasp) of a pick command: where its approach ends."""
    approach = next(s for s in cmd.steps if isinstance(s, Motion) and s.kind == "approach")
    return cmd.base, approach.motion.trajectory.q[-1]


def _pick(world, oid, riders=()):
    cmd = pick(world, MotionPlanner(world), oid, riders=tuple(riders))
    assert isinstance(cmd, Command), cmd.message()
    return cmd


def _stack(world, ids):
    for low, up in zip(ids, ids[1:], strict=False):
        world.set_object_pose(up, place_on_object(world.object_pose(low), world.rest_height(world.category(low), world.category(up))))
        settle(world, 0.2)


def test_chord_grasps_close_tangentially_with_the_hand_leaning_outwards():
    for cat in ("salad_plate", "large_plate", "bowl", "small_bowl", "pot"):
        chords = [g for g in grasps_for(cat) if g.kind == "chord"]
        assert len(chords) == 24 and all(g.stack for g in chords)
        for g in chords:
            pos, closing, approach = g.tcp_in_object[:3, 3], g.tcp_in_object[:3, 1], g.approach
            radial = np.array([pos[0], pos[1], 0.0]) / np.hypot(pos[0], pos[1])
            assert abs(closing @ radial) < 1e-9 and abs(closing[2]) < 1e-9  # tangential, horizontal
            lean = np.degrees(np.arctan2(-approach @ radial, -approach[2]))
            assert min(abs(lean - t) for t in (45.0, 30.0, 10.0)) < 1e-9


def test_salad_plate_under_bowl_cup_lid_has_a_collision_free_grasp(make_world):
    """demo_9's heuristic stack: every top-down rim grasp hits the riders, a chord pinch does not."""
    world = make_world(load_scene(DEMO_9))
    settle(world, 0.2)
    _stack(world, ["salad_plate_0", "small_bowl_0", "cup_0", "lid_0"])
    assert world.stack_above("salad_plate_0") == ["small_bowl_0", "cup_0", "lid_0"]
    cmd = _pick(world, "salad_plate_0", riders=["small_bowl_0", "cup_0", "lid_0"])
    assert cmd.grasp.kind == "chord"
    base, arm = _grasp_config(cmd)
    world.set_robot(base=base, arm=arm, gripper=cmd.grasp.width)
    assert is_collision_free(world, ignore=[("salad_plate_0", "robot")])
    pose = world.object_pose("salad_plate_0")
    for g in grasps_for("salad_plate"):
        if g.kind == "rim":
            from robots.ik import IKFailure, solve_ik

            with pytest.raises(IKFailure):
                solve_ik(g.tcp_world(pose), base, world.config.arm, attempts=2,
                         is_valid=lambda q, g=g: is_collision_free(world, arm=q, gripper=g.width))


@pytest.mark.parametrize(("outer", "inner", "kind"), [
    ("large_plate", "plate", "chord"), ("plate", "salad_plate", "chord"),  # the outer finger clears the wall
    ("shallow_bowl", "saucer", "chord"),  # a 10 deg lean keeps the hand off the bowl's wall
    ("pot", "cup", "chord"),  # a vertical pinch keeps the hand inside the pot's wall
    ("small_bowl", "lid", "top"),  # the knob grasp's fingers fit inside the bowl
])
def test_nested_object_can_be_held_where_it_is_placed(make_world, outer, inner, kind):
    """An object resting in a larger one: a grasp reaches it there, so the place pose is feasible
    (the hand is where it would be at release), and its fingers close on the object there."""
    world = make_world(sim_scene([outer, inner], seed=2))
    settle(world, 0.2)
    _stack(world, [f"{outer}_0", f"{inner}_0"])
    cmd = _pick(world, f"{inner}_0")
    assert cmd.grasp.kind == kind
    base, arm = _grasp_config(cmd)
    world.set_robot(base=base, arm=arm, gripper=cmd.grasp.width)
    world.command(base=base, arm=arm, gripper=cmd.grasp.width)
    assert close_gripper(world, f"{inner}_0") < cmd.grasp.width


def test_three_high_stack_is_lifted_by_a_chord_pinch_and_carried_intact(make_world):
    world = make_world(sim_scene(["plate", "bowl", "cup"], seed=3))
    settle(world, 0.2)
    ids = ["plate_0", "bowl_0", "cup_0"]
    _stack(world, ids)
    before = {i: world.object_pose(i) for i in ids}
    cmd = _pick(world, "plate_0", riders=ids[1:])
    assert cmd.grasp.kind == "chord"
    runner = StepRunner(world)
    runner.execute(cmd)  # the fingers close in physics (raises unless both touch), the lift runs in physics
    assert world.robot.gripper_width() < cmd.grasp.width - 0.01
    settle(world, 0.3)
    rise = world.object_pose("plate_0")[2, 3] - before["plate_0"][2, 3]
    assert rise == pytest.approx(0.10, abs=0.01) or rise == pytest.approx(0.05, abs=0.01)
    for i in ids:  # lifted together, nothing slid off
        assert world.object_pose(i)[2, 3] - before[i][2, 3] == pytest.approx(rise, abs=0.003), i
    held = rider_poses(world)
    goal = world.robot.base_pose() + np.array([1.0, 0.0, 0.0])
    carry = drive(world, MotionPlanner(world), goal, "carry the stack 1 m")
    assert isinstance(carry, Command) and all(s.mode == "physics" for s in carry.steps if isinstance(s, Motion))
    runner.execute(carry)
    settle(world, 0.3)
    intact = stack_intact_records(world, held, "the drive")
    assert all(c.ok and c.value < 0.003 for c in intact), intact


def test_knob_grasp_pinches_the_knob_not_the_disc(make_world):
    """At the open width the fingers are clear of the lid; closing stops on the knob (~24 mm)."""
    import pybullet as pb

    world = make_world(sim_scene(["lid"], seed=2))
    settle(world, 0.2)
    cmd = _pick(world, "lid_0")
    base, arm = _grasp_config(cmd)
    world.set_robot(base=base, arm=arm, gripper=cmd.grasp.width)
    world.collision_mode("physics")
    pb.performCollisionDetection(physicsClientId=world.client)
    for link in world.robot.finger_links:
        pts = pb.getClosestPoints(world.robot.body, world.objects["lid_0"].body, 0.01, linkIndexA=link,
                                  physicsClientId=world.client)
        assert min(p[8] for p in pts) > 0.001
    world.command(base=base, arm=arm, gripper=cmd.grasp.width)
    width = close_gripper(world, "lid_0")
    assert width < cmd.grasp.width - 0.008


def test_a_rider_slides_on_the_object_below_it_not_on_the_grasped_one(make_world):
    """A cup sliding on its saucer carries its lid along: the lid has not slid on the cup (n9 H5
    seed 9804: a lid carried 15.6 mm over a pot by its cup failed its 10 mm bound on the cup)."""
    world = make_world(sim_scene(["saucer", "cup", "lid"], seed=3))
    ids = ["saucer_0", "cup_0", "lid_0"]
    _stack(world, ids)
    world.attach("saucer_0", riders=ids[1:])

    def shift(oids, dx):
        for oid in oids:
            pose = world.object_pose(oid).copy()
            pose[0, 3] += dx
            world.set_object_pose(oid, pose)

    before = rider_poses(world)
    shift(ids[1:], 0.015)  # cup and lid together, 15 mm across the saucer (35 mm keep the cup on it)
    records = {c.object_id: c for c in stack_intact_records(world, before, "the drive")}
    assert records["cup_0"].ok and records["cup_0"].target == "saucer_0"
    assert records["cup_0"].value == pytest.approx(0.015, abs=1e-6)
    assert records["lid_0"].ok and records["lid_0"].target == "cup_0" and records["lid_0"].value < 1e-6
    shift(["lid_0"], 0.015)  # now the lid alone: 15 mm on the cup, more than its 10 mm
    lid = next(c for c in stack_intact_records(world, before, "the drive") if c.object_id == "lid_0")
    assert not lid.ok and lid.value == pytest.approx(0.015, abs=1e-6)
    assert "slid 15.0 mm on cup_0 during the drive" in lid.reasons[0]
