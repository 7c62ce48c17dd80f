"""The yaws a place tries: a round stack with riders keeps its yaw at every standing pose first,
then turns (its wrist turn timed so the riders stay) rather than being unstacked."""

import numpy as np
import pytest

from robots.kinematics import yaw_of
from scenes.layout_sim import scene_from_categories
from scenes.world import World
from tamp.grasps import place_on_surface
from tamp.skills import Command, MotionPlanner, pick
from tamp.skills.candidates import aligned_yaws
from tamp.skills.command import Motion
from tamp.skills.place import place, place_yaws

from .conftest import settle_cup_on_tray


def _gap(a, b):
    return abs(float(np.angle(np.exp(1j * (a - b)))))


@pytest.mark.parametrize("free_yaw, riders", [(True, True), (True, False), (False, True), (False, False)])
def test_place_yaws_keep_the_held_yaw_first_and_a_round_stack_turns_only_later(free_yaw, riders):
    yaws = aligned_yaws(0.3, 8 if free_yaw else 4)
    keep = 1.0
    first, later = place_yaws(yaws, keep, free_yaw, riders)
    ordered = sorted(yaws, key=lambda y: _gap(y, keep))
    assert first + later == ([keep] if free_yaw else []) + ordered  # every yaw, the nearest first
    if free_yaw and riders:
        assert first == [keep] and later == ordered
        first, later = place_yaws(yaws, yaws[2], free_yaw, riders)  # the kept yaw one of them: not twice
        assert first == [yaws[2]] and sorted(later) == sorted(yaws[:2] + yaws[3:])
    else:
        assert later == []


def test_a_round_stack_tries_its_kept_yaw_at_every_pose_then_the_other_yaws():
    """A plate with a cup on it, lifted: the place tries the yaw that keeps the stack as it is
    relative to the base at every standing pose first, and then, where none of those was feasible,
    the other yaws (before: the kept yaw only, and a plate's stack that could not be put in its
    cabinet slot so was unstacked rider by rider, generated n15 H4 seed 10690)."""
    scene = scene_from_categories(["plate", "cup"], 0, "round-stack")
    with World(scene) as world:
        settle_cup_on_tray(world, "plate")
        mp = MotionPlanner(world)
        cmd = pick(world, mp, "plate_0", riders=("cup_0",))
        assert isinstance(cmd, Command), cmd
        for step in cmd.steps:  # the pick's end state, kinematically: the plate lifted with its cup
            if isinstance(step, Motion):
                world.set_robot(**{"arm" if step.group == "arm" else "base": step.motion.trajectory.q[-1]})
        world.set_robot(gripper=cmd.grasp.contact_width)
        world.attach("plate_0", riders=["cup_0"])
        base0, held = world.robot.base_pose(), world.object_pose("plate_0")
        to_obj = world.grasp.tcp_to_object
        tried = []

        def no_ik(pose, seeds, is_valid, attempts=6):  # every candidate refused: all of them are tried
            base = world.robot.base_pose()
            kept = _gap(yaw_of(pose @ to_obj), yaw_of(held) + base[2] - base0[2]) < 1e-6
            tried.append((tuple(np.round(base, 6)), kept))
            return None

        mp.ik = no_ik
        xy = held[:2, 3] + np.array([0.05, 0.0])
        target = place_on_surface(float(xy[0]), float(xy[1]), world.layout.table.height)
        # a pick's first look-ahead (turn_riders off): the kept yaw only
        assert not place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=aligned_yaws(0.0, 8),
                         free_yaw=True, turn_riders=False)
        assert len(tried) >= 2 and all(kept for _, kept in tried)
        kept_only = list(tried)
        tried.clear()
        out = place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=aligned_yaws(0.0, 8),
                    free_yaw=True)
        assert not out
        first = [kept for _, kept in tried].index(False)  # the first candidate with another yaw
        poses = [b for b, _ in tried[:first]]
        assert len(set(poses)) >= 2  # the kept yaw at each pose, before any other yaw
        assert tried[:len(kept_only)] == kept_only  # as the kept-yaw-only look-ahead tries them
        turned = {b for b, kept in tried[first:] if not kept}
        assert len(set(poses) & turned) >= 2  # then the other yaws at those poses (those whose hand moves
        # at most RIDER_TRANSFER: a plate is held at its rim, so a turn moves the hand)
        world.detach()
