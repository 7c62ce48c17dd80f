"""Replaying a drive with arm motions during it (StepRunner.play_together): the frames of a GIF
show the robot where the plan has it at each frame's time, and the replay ends on the plan."""

import numpy as np

from scenes.world import World
from tamp.execution.gif import GifRecorder
from tamp.execution.motion_steps import StepRunner
from tamp.motion.pipeline import TimedMotion
from tamp.motion.trajectory import TimedTrajectory
from tamp.skills.command import Motion, Together

from .conftest import sim_scene


def _motion(group: str, kind: str, start, end, samples: int, label: str) -> Motion:
    q = np.linspace(np.asarray(start, float), np.asarray(end, float), samples)
    zeros = np.zeros_like(q)
    return Motion(group, kind, TimedMotion("x", None, TimedTrajectory(q, zeros, zeros), 0.0, 0.0), label)


class _Frames(GifRecorder):
    """A recorder that notes where the robot stands at each frame instead of rendering it."""

    def __init__(self, interval_s: float):
        super().__init__(interval_s)
        self.poses: list[tuple[float, np.ndarray, np.ndarray]] = []

    def capture(self, world, clock: float) -> None:
        self.poses.append((clock, world.robot.base_pose().copy(), world.robot.arm_q().copy()))
        self._next = clock + self.interval_s


def test_frames_during_a_drive_show_the_tuck_then_the_base_alone_then_the_transit():
    with World(sim_scene(["cup"])) as world:
        base0, home = world.robot.base_pose(), np.asarray(world.config.home, float)
        out, pre = home + 0.3, home - 0.2
        world.set_robot(arm=out)
        drive = _motion("base", "base", base0, base0 + [1.0, 0.0, 0.0], 1001, "drive")     # 0-1 s
        tuck = _motion("arm", "transit", out, home, 301, "tuck")                            # 0-0.3 s
        transit = _motion("arm", "transit", home, pre, 401, "transit")                      # 0.8-1.2 s
        step = Together(drive, (tuck, transit), (0.0, 0.8), lead=1)
        frames = _Frames(0.1)
        runner = StepRunner(world, gif=frames)
        runner.play_together(step)
        assert abs(runner.clock - 1.2) < 1e-9
        assert len(frames.poses) == 1 + 12  # the start, then every 0.1 s to 1.2 s
        for clock, base, arm in frames.poses[1:]:
            k = int(round(clock * 1000))
            np.testing.assert_allclose(base, drive.motion.trajectory.q[min(k, 1000)], atol=1e-6)
            if k <= 300:
                expect = tuck.motion.trajectory.q[k]
            elif k < 800:
                expect = home  # between the two: the arm waits at the tuck's end
            else:
                expect = transit.motion.trajectory.q[k - 800]
            np.testing.assert_allclose(arm, expect, atol=1e-6, err_msg=f"t = {clock:.1f} s")
        np.testing.assert_allclose(world.robot.base_pose(), base0 + [1.0, 0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(world.robot.arm_q(), pre, atol=1e-9)
        kinds = [(s.kind, s.offset_s) for s in runner.steps]
        assert kinds == [("transit", None), ("base", 0.0), ("transit", 0.8)]  # planned order, offsets
