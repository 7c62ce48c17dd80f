"""A transfer with riders on board is planned level (tamp.motion.level) where its straight line would tilt them off."""

import numpy as np
import pytest

from scenes.world import World
from tamp.skills import Command, MotionPlanner, pick
from tamp.skills.command import Motion

from .conftest import settle_cup_on_tray


def test_a_transfer_with_riders_is_planned_level_where_its_straight_line_would_tilt_them_off():
    """A tray with a cup on it, held above the table: the straight line to a level goal in the
    same wrist branch tilts the tray past what the cup's friction holds (the rider timing refuses
    it), so the transfer is planned level (tamp.motion.level) and timed with the riders on."""
    from robots.kinematics import tcp_transform
    from scenes.layout_sim import scene_from_categories
    from tamp.motion.carry_limits import RiderSlipError, arm_carry_timing, carry_limit_of
    from tamp.motion.level import levelled, tilt_sine
    from tamp.motion.planning import segment_states
    from tamp.skills.command import PHYSICS

    scene = scene_from_categories(["tray", "cup"], 0, "level")
    with World(scene) as world:
        settle_cup_on_tray(world)
        mp = MotionPlanner(world)
        cmd = pick(world, mp, "tray_0", riders=("cup_0",))
        assert isinstance(cmd, Command)
        for step in cmd.steps:  # the pick's end state, kinematically: the tray lifted with its cup
            if isinstance(step, Motion):
                world.set_robot(**{"arm" if step.group == "arm" else "base": step.motion.trajectory.q[-1]})
        world.set_robot(gripper=cmd.grasp.contact_width)
        world.attach("tray_0", riders=["cup_0"])
        hold = mp.level_hold(PHYSICS)
        # friction 0.5 on 0.5: the capped 1.75 m/s^2, half of it for the tilt: sine 0.0892 (5.1 deg)
        assert hold is not None and len(hold.axes) == 2 and hold.max_sin == pytest.approx(0.5 * 1.75 / 9.81)
        start = world.robot.arm_q()
        bounds = (world.config.arm.position_min, world.config.arm.position_max)
        free = mp.checker(held_clearance=0.0)
        goal = None
        for delta in ([0.6, -0.84, 0.94, 0.11, -0.52, -0.2, 0.0], [0.7, 0.18, -1.06, -0.28, -1.11, -0.06, 0.0]):
            q = levelled(np.clip(start + np.array(delta), *bounds), hold, bounds)
            line = segment_states(start, q, 0.01) if q is not None else []
            if q is not None and free(q) and max(tilt_sine(x, hold) for x in line) > hold.max_sin:
                goal = q
                break
        assert goal is not None
        base = world.robot.base_pose()
        poses = lambda q: [tcp_transform(q, base) @ rel  # noqa: E731
                           for rel in (world.grasp.tcp_to_object, *world.grasp.riders.values())]
        with pytest.raises(RiderSlipError, match="tilts"):
            arm_carry_timing(np.array([start, goal]), mp.limits, carry_limit_of(world), poses)
        with world.saved():
            world.set_robot(arm=start)  # the checker leaves the arm where it checked last
            m = mp.arm_to(goal, free, "transfer", "above", PHYSICS)
        q = m.motion.trajectory.q
        assert np.allclose(q[0], start) and np.allclose(q[-1], goal)
        assert max(tilt_sine(x, hold) for x in q[::5]) <= hold.max_sin
        assert "riders' demand" in m.motion.trajectory.note and m.motion.path.stats.planner.endswith("+level")

