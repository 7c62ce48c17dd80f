"""Action-level choices of the executor (tamp.execution.actions) on a real world, planning only."""

import numpy as np
import pybullet as pb

from scenes.layout_sim import scene_from_categories
from scenes.world import World
from scenes.world_physics import settle
from tamp.execution.actions import LOOK_AHEAD_BASES, ActionExecutor
from tamp.execution.motion_steps import StepRunner
from tamp.grasps import place_on_surface
from tamp.skills import MotionPlanner, pick


def test_a_slot_whose_centre_is_crowded_is_placed_a_few_millimetres_off_it():
    """A neighbour 6 mm from where the lid would stand in its slot (within the 8 mm clearance):
    the place goes a few millimetres off the centre, away from it, inside the final check's 10 mm."""
    scene = scene_from_categories(["lid", "saucer"], 0, "crowded_slot")
    with World(scene) as w:
        settle(w, 0.2)
        mp = MotionPlanner(w)
        ex = ActionExecutor(w, mp, StepRunner(w))
        sx, sy = w.layout.slots["lid_0"]
        h = w.layout.cabinet.height
        x = sx + sum(_half_width(w, o) for o in ("lid_0", "saucer_0"))
        on_table = w.object_pose("lid_0")
        w.set_object_pose("lid_0", place_on_surface(sx, sy, h))  # where the centre place would put it
        for _ in range(3):  # the saucer 6 mm from it (AABBs carry a contact margin: measure the gap)
            w.set_object_pose("saucer_0", place_on_surface(x, sy, h))
            x -= _gap(w, "lid_0", "saucer_0") - 0.006
        w.set_object_pose("saucer_0", place_on_surface(x, sy, h))
        assert abs(_gap(w, "lid_0", "saucer_0") - 0.006) < 5e-4
        w.set_object_pose("lid_0", on_table)
        settle(w, 0.3)
        cmd = pick(w, mp, "lid_0")
        assert cmd
        ex.steps.execute(cmd)
        placed = ex.place_in_slot("lid_0", (sx, sy))
        assert placed, placed.message()
        dx, dy = placed.place_pose[0, 3] - sx, placed.place_pose[1, 3] - sy
        assert dx < -0.003 and abs(dy) < 1e-9  # away from the saucer, along the row
        assert np.hypot(dx, dy) <= 0.008
        assert placed.expected_xy == (sx, sy)


def _half_width(world, oid: str) -> float:
    """Half the x extent of the object's collision shapes (round objects: the radius)."""
    body = world.objects[oid].body
    lo, hi = pb.getAABB(body, -1, physicsClientId=world.client)
    for link in range(pb.getNumJoints(body, physicsClientId=world.client)):
        a, b = pb.getAABB(body, link, physicsClientId=world.client)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    return float(hi[0] - lo[0]) / 2


def _gap(world, a: str, b: str) -> float:
    pts = pb.getClosestPoints(world.objects[a].body, world.objects[b].body, 0.1, physicsClientId=world.client)
    return float(min(p[8] for p in pts))


def _stacked(join: bool, monkeypatch):
    """Run ``stack cup_0 on saucer_0`` in a fresh world (joined motions off unless ``join``):
    (the action's step records, its checks)."""
    from tamp.task_plan import Action

    with monkeypatch.context() as m:
        if not join:
            m.setattr(MotionPlanner, "joined", lambda self, *a, **k: None)
        with World(scene_from_categories(["saucer", "cup"], 0, "stack_two")) as w:
            settle(w, 0.2)
            ex = ActionExecutor(w, MotionPlanner(w), StepRunner(w))
            checks = ex.stack(Action("stack", 0, ("cup_0",), "saucer_0", 0.0))
            return ex.steps.take_steps(), checks


def test_a_stack_lifts_carries_and_lowers_in_one_motion_without_stopping_between(monkeypatch):
    """The lift that ends the pick, the transfer above the place and the lowering run as one motion
    (planned from the lift's end before the lift runs); the cup still rests on the saucer, sooner."""
    joined, checks = _stacked(True, monkeypatch)
    apart, checks_apart = _stacked(False, monkeypatch)
    assert all(c.ok for c in checks) and all(c.ok for c in checks_apart)
    labels = [s.label for s in joined]
    assert "lift cup_0, then above the place of cup_0, then lower cup_0 onto saucer_0" in labels
    assert not any(", then " in s.label for s in apart)
    assert [s.kind for s in apart if s.kind in ("retreat", "transfer", "place")][:3] == ["retreat", "transfer", "place"]
    assert sum(s.duration_s for s in joined) < sum(s.duration_s for s in apart) - 0.1


def test_a_stack_whose_place_is_reached_only_from_the_far_side_is_picked_from_there():
    """The standing poses are ordered from a pose on the cabinet's side of the table (as a drive
    back from the cabinet orders them), where the cup is in reach but the pot it goes on, near the
    far edge, is not: a pick from there would be followed by a carry round the table. The robot
    stands on the far side, so the pick from the place's side, which needs no drive at all, is
    the faster one and is kept (before, the first feasible pick in that order was)."""
    from tamp.motion.planning import seed_planners
    from tamp.skills.candidates import shared_bases, side_of
    from tamp.task_plan import Action

    seed_planners(7)
    with World(scene_from_categories(["pot", "cup"], 0, "far_side")) as w:
        t = w.layout.table
        w.set_object_pose("pot_0", place_on_surface(t.center[0] + 0.2, t.center[1] - 0.32, t.height))
        w.set_object_pose("cup_0", place_on_surface(t.center[0] - 0.2, t.center[1] - 0.24, t.height))
        settle(w, 0.3)
        toward = int(np.sign(w.layout.cabinet.center[1] - t.center[1]))
        poses = w.base_poses_near(w.object_pose("cup_0")[:2, 3], "table")
        near = next(b for b in poses if side_of(w, b) == (0, toward))
        w.set_robot(base=next(b for b in poses if side_of(w, b) == (0, -toward)))
        ex = ActionExecutor(w, MotionPlanner(w), StepRunner(w))
        bases = shared_bases(w, w.object_pose("cup_0")[:2, 3], w.object_pose("pot_0")[:2, 3], near)
        assert side_of(w, bases[0]) == (0, toward)  # the standing poses tried first are on the cabinet's side
        seen = []
        near_pick = pick(w, ex.mp, "cup_0", bases=[b for b in bases if side_of(w, b) == (0, toward)],
                         then=lambda: seen.append(ex.place_on("cup_0", "pot_0", LOOK_AHEAD_BASES, join=False)) or seen[-1])
        assert near_pick  # a pick from there, with a place after it, is feasible,
        assert side_of(w, seen[-1].base) == (0, -toward)  # and that place is reached from the far side only
        cmd = ex._stack_pick(Action("stack", 0, ("cup_0",), "pot_0", 0.0), near)
        assert cmd, cmd.message()
        assert side_of(w, cmd.base) == (0, -toward)  # the far side, where the robot stands


def test_a_place_reached_from_the_robots_side_of_the_table_does_not_drive_round_it():
    """The bowl stands a little past the table's middle, nearer its far side: a place on it from
    the robot's side of the table reaches it, so the place stands there instead of driving round
    the table to the pose that faces the bowl from its nearest side (8.3 s before, 2.0 s now)."""
    from robots.kinematics import shoulder_distance
    from tamp.motion.planning import seed_planners
    from tamp.skills.candidates import REACH, side_of

    seed_planners(7)
    with World(scene_from_categories(["bowl", "cup"], 0, "near_side")) as w:
        t = w.layout.table
        w.set_object_pose("bowl_0", place_on_surface(t.center[0] + 0.2, t.center[1] - 0.22, t.height))
        w.set_object_pose("cup_0", place_on_surface(t.center[0] - 0.2, t.center[1] + 0.15, t.height))
        settle(w, 0.3)
        here = (0, int(np.sign(w.layout.cabinet.center[1] - t.center[1])))  # the cabinet's side
        base = next(b for b in w.base_poses_near(w.object_pose("cup_0")[:2, 3], "table") if side_of(w, b) == here)
        w.set_robot(base=base)
        mp = MotionPlanner(w)
        ex = ActionExecutor(w, mp, StepRunner(w))
        cmd = pick(w, mp, "cup_0", bases=[base])
        assert cmd, cmd.message()
        ex.steps.execute(cmd)
        faces = w.base_poses_near(w.object_pose("bowl_0")[:2, 3], "table")[0]
        assert side_of(w, faces) != here  # the pose nearest the bowl (the matched pose's side) is on the far side
        assert shoulder_distance(w.robot.base_pose(), w.object_pose("bowl_0")[:2, 3]) > REACH  # not placed without a drive
        placed = ex.place_on("cup_0", "bowl_0")
        assert placed, placed.message()
        assert side_of(w, placed.base) == here


def test_a_round_stacks_pick_turns_its_place_only_where_no_grasp_keeps_the_yaw():
    """A plate with a cup on it: the grasp_stack pick's look-ahead places keep the stack's yaw
    first; only where no grasp then has a feasible place (here: every kept-yaw-only look-ahead
    refused) is the pick planned again with the turned yaws, and found."""
    from tamp.skills.command import Infeasible
    from tamp.task_plan import Action

    with World(scene_from_categories(["plate", "cup"], 0, "round_stack_pick")) as w:
        settle(w, 0.2)
        on_plate = np.eye(4)
        on_plate[2, 3] = w.rest_height("plate", "cup")
        w.set_object_pose("cup_0", w.object_pose("plate_0") @ on_plate)
        settle(w, 0.3)
        ex = ActionExecutor(w, MotionPlanner(w), StepRunner(w))
        action = Action("grasp_stack", 0, ("plate_0", "cup_0"), "cabinet", 0.0)
        xy = w.layout.slots["plate_0"]
        asked = []
        real = ex.place_in_slot

        def look_ahead(bottom, at, max_bases=None, join=True, turn_riders=True):
            asked.append(turn_riders)
            return real(bottom, at, max_bases, join, turn_riders)

        ex.place_in_slot = look_ahead
        assert ex._grasp_stack_pick(action, xy)
        assert asked and not any(asked)  # a kept-yaw place was found: no second pass

        def kept_refused(bottom, at, max_bases=None, join=True, turn_riders=True):  # as if no kept yaw fitted
            asked.append(turn_riders)
            if not turn_riders:
                return Infeasible("place", "kept yaw refused", (bottom,))
            return real(bottom, at, max_bases, join, turn_riders)

        asked.clear()
        ex.place_in_slot = kept_refused
        cmd = ex._grasp_stack_pick(action, xy)
        assert cmd, cmd.message()
        assert False in asked and True in asked and asked.index(True) > asked.index(False)


def test_a_rectangle_goes_into_its_slot_unturned_where_a_turn_would_reach_the_next_slot():
    """A towel held turned: the place keeps it at 0 or 180 deg in the slot (the slots are packed
    unturned), though a quarter turn is the nearest yaw for the wrist; a quarter turn stays last."""
    import math

    from tamp.execution.actions import stays_in_slot
    from tamp.skills import place

    assert [stays_in_slot("towel", math.radians(a)) for a in (0, 90, 180, -90)] == [True, False, True, False]
    assert stays_in_slot("sponge", math.pi / 2)  # small enough to turn within its share of the gap
    assert not stays_in_slot("sponge", math.pi / 4)
    scene = scene_from_categories(["towel", "plate"], 0, "turned_towel")
    quarter = []
    for table_yaw in (0.0, math.pi / 2):
        with World(scene) as w:
            pose = w.object_pose("towel_0")
            c, s = math.cos(table_yaw), math.sin(table_yaw)
            pose[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            w.set_object_pose("towel_0", pose)
            settle(w, 0.3)
            mp = MotionPlanner(w)
            ex = ActionExecutor(w, mp, StepRunner(w))
            cmd = pick(w, mp, "towel_0")
            assert cmd, cmd.message()
            ex.steps.execute(cmd)
            xy = w.layout.slots["towel_0"]
            placed = ex.place_in_slot("towel_0", xy)
            assert placed, placed.message()
            yaw = math.atan2(placed.place_pose[1, 0], placed.place_pose[0, 0])
            assert abs(math.sin(yaw)) < 1e-6  # 0 or 180 deg
            target = place_on_surface(float(xy[0]), float(xy[1]), w.layout.cabinet.height)
            nearest = place(w, mp, target, "cabinet", "cabinet", open_width=ex.open_width,
                            yaws=[0.0, math.pi / 2, math.pi, -math.pi / 2])  # every yaw, nearest first
            assert nearest
            quarter.append(abs(math.cos(math.atan2(nearest.place_pose[1, 0], nearest.place_pose[0, 0]))) < 1e-6)
    assert any(quarter)  # without the preference one of the two would have gone in turned
