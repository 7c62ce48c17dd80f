"""After a release the hand backs away in physics while the placed object settles, as on the robot."""

import numpy as np
import pytest

from scenes.world import World
from scenes.world_physics import check_rest, settle
from tamp.execution.motion_steps import StepRunner
from tamp.grasps import RELEASE_MIN_OPENING, RELEASE_OPENING, place_on_object
from tamp.skills import Command, MotionPlanner, pick, place
from tamp.skills.command import PHYSICS, Motion, Open, Settle
from tamp.skills.place import SETTLE_S, SETTLE_STEP, settle_after

from .conftest import far_object_scene


def test_the_settling_left_after_a_retreat_is_the_rest_of_settle_s():
    (rest,) = settle_after(0.25, "cup_0")
    assert rest.seconds == pytest.approx(SETTLE_S - 0.25) and rest.label == "settle cup_0"
    assert settle_after(SETTLE_S, "cup_0") == []
    assert settle_after(SETTLE_S - SETTLE_STEP / 2, "cup_0") == []
    assert settle_after(SETTLE_S + 0.3, "cup_0") == []


def test_a_place_retreats_in_physics_and_settles_only_what_is_left():
    with World(far_object_scene("release")) as world:
        settle(world, 0.2)
        mp = MotionPlanner(world)
        got = pick(world, mp, "cup_0")
        assert isinstance(got, Command), got
        runner = StepRunner(world)
        runner.execute(got)
        runner.take_steps()  # the pick's
        target = place_on_object(world.object_pose("saucer_0"), world.rest_height("saucer", "cup"))
        cmd = place(world, mp, target, "saucer_0", "table", open_width=got.grasp.width, yaws=[0.0, np.pi / 2])
        assert isinstance(cmd, Command), cmd
        k = next(i for i, s in enumerate(cmd.steps) if isinstance(s, Open))
        holding = world.robot.gripper_width()
        assert got.grasp.width - holding > RELEASE_OPENING + 0.005  # a grasp that approached wide open
        # the release opens only enough to back out clear of the cup, not back to the approach's opening
        assert holding + RELEASE_MIN_OPENING - 1e-9 <= cmd.steps[k].width <= holding + RELEASE_OPENING + 1e-9
        retreat, *rest = cmd.steps[k + 1:]
        assert isinstance(retreat, Motion) and retreat.kind == "retreat" and retreat.mode == PHYSICS
        retreat_s = retreat.motion.trajectory.duration
        assert 0.0 < retreat_s
        settles = [s for s in rest if isinstance(s, Settle)]
        assert sum(s.seconds for s in settles) == pytest.approx(max(SETTLE_S - retreat_s, 0.0), abs=SETTLE_STEP)
        runner.execute(cmd)
        placed = runner.released["cup_0"]
        check = check_rest(world, "cup_0", "saucer_0", placed=placed)
        assert check.ok, check.reasons
        records = runner.take_steps()
        labels = [s.label for s in records]
        assert labels.index("retreat from cup_0") == labels.index("release cup_0") + 1
        release = records[labels.index("release cup_0")]
        assert release.duration_s <= RELEASE_OPENING / world.config.gripper.max_speed + 0.05 + world.time_step + 1e-9
