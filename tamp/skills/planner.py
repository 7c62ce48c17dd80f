"""Motions planned (not executed) on a World: each call plans from the robot's current kinematic
state, times the motion, and leaves the robot at its end, so a skill strings a command together
inside ``World.saved()`` and nothing moves for real.

The one door from the skills to the motion layer (tamp.motion.pipeline) and to the arm's IK.
"""

from __future__ import annotations

import numpy as np

from robots.kinematics import wrap_angle
from tamp.motion.level import LevelHold
from tamp.motion.pipeline import (
    join_lines,
    line_checker,
    plan_timed_base_motion,
    plan_timed_cartesian_motion,
    plan_timed_joint_motion,
)
from tamp.motion.planning import IsValid, PlanningFailure
from tamp.motion.world_kinematics import WorldKinematics
from tamp.skills.command import KINEMATIC, PHYSICS, Motion
from tamp.skills.routes import table_routes

BASE_MARGIN = 1.0  # m of free floor around the table and cabinet for base planning
SAMPLE_ATTEMPTS = 3  # rounds of the sampling planner for a drive, the budget doubling each (1 + 2 + 4 s of checks)


class RiderSlip(PlanningFailure):
    """No timing of an arm motion keeps friction-held riders on the held object."""

    reason = "riders would slide"


class ArmOverload(PlanningFailure):
    """The arm cannot hold the held stack somewhere on a motion's path (joint torque limits)."""

    reason = "arm torque limit"


class MotionPlanner:
    """Plans, times and applies (kinematically) arm, Cartesian and base motions on ``world``."""

    def __init__(self, world, *, planner: str = "RRTConnect", time_limit: float = 1.0):
        self.world, self.planner, self.time_limit = world, planner, time_limit
        self.limits, self.base_limits = world.config.arm, world.config.base  # the world's robot config
        self.friction_limited = True  # carrying drives keep the stack within its friction limit
        self.join_lines = True  # joint motions run into and out of their lines without stops (joined)
        self.kinematics = WorldKinematics(world)
        self.routes = table_routes(world)  # drives round the table (tamp.skills.routes)
        t, c = world.layout.table, world.layout.cabinet
        x_lo = min(t.center[0] - t.size[0] / 2, c.center[0] - c.size[0] / 2) - BASE_MARGIN
        x_hi = max(t.center[0] + t.size[0] / 2, c.center[0] + c.size[0] / 2) + BASE_MARGIN
        y_lo = min(t.center[1] - t.size[1] / 2, c.center[1] - c.size[1] / 2) - BASE_MARGIN
        y_hi = max(t.center[1] + t.size[1] / 2, c.center[1] + c.size[1] / 2) + BASE_MARGIN
        self.base_bounds = ((x_lo, x_hi), (y_lo, y_hi))

    def checker(self, group: str = "arm", allowed=(), held_clearance: float = 0.0):
        """A collision checker for the world as it is now (make a new one after attach/detach);
        ``held_clearance``: the gap held objects keep to the other objects (world_checker)."""
        from tamp.motion.world_adapter import world_checker

        return world_checker(self.world, group, allowed=allowed, held_clearance=held_clearance)

    def ik(self, pose: np.ndarray, seeds, is_valid, attempts: int = 6) -> np.ndarray | None:
        """A valid IK solution at the current base (deterministic restarts), or None."""
        return self.kinematics.ik(pose, seeds, is_valid, attempts)

    def arm_to(self, goal: np.ndarray, is_valid, kind: str, label: str, mode: str = KINEMATIC,
               phase: str = "main") -> Motion:
        """OMPL joint motion (straight line first) to ``goal``; raises PlanningFailure.

        Blended timing; physics motions (friction-held riders) stop at their waypoints, as drives do,
        on a path kept level (tamp.motion.level)."""
        start = self.world.robot.arm_q()
        m = plan_timed_joint_motion(start, np.asarray(goal, dtype=float), is_valid, self.limits, kind,
                                    self.planner, self.time_limit, blended=(mode == KINEMATIC),
                                    level=self.level_hold(mode))
        m = self._rider_timed(m, mode)
        self.world.set_robot(arm=m.trajectory.q[-1])
        return Motion("arm", kind, m, label, mode, phase)

    def arm_line(self, target: np.ndarray, is_valid, kind: str, label: str, mode: str = KINEMATIC,
                 phase: str = "main") -> Motion:
        """Straight-line tool motion to ``target`` (4x4), timed along the line (stopping at its
        waypoints where that is not kept: tamp.motion.line_timing); raises PlanningFailure."""
        start = self.world.robot.arm_q()
        k = self.kinematics
        m = plan_timed_cartesian_motion(start, target, k.fk, k.ik_step, is_valid, self.limits, kind)
        m = self._rider_timed(m, mode)
        self.world.set_robot(arm=m.trajectory.q[-1])
        return Motion("arm", kind, m, label, mode, phase)

    def joined(self, head: Motion | None, head_valid: IsValid | None, joint: Motion, joint_valid: IsValid,
               tail: Motion | None, tail_valid: IsValid | None, kind: str, phase: str = "main") -> Motion | None:
        """The kinematic line ``head`` (or None), arm motion ``joint`` and line ``tail`` (or None),
        planned one after another with the checkers given, as one motion that runs from one into
        the next without stopping (tamp.motion.pipeline.join_lines), labelled with all of them; or
        None where that is not kept or ``join_lines`` is off (then they run as they are). The robot
        stays where it is."""
        if not self.join_lines:
            return None
        parts = [m for m in (head, joint, tail) if m is not None]
        if any(m.group != "arm" or m.mode != KINEMATIC for m in parts):
            raise ValueError("joined: kinematic arm motions only")
        fk = self.kinematics.fk

        def on(m: Motion | None):
            return None if m is None else line_checker(m.motion.trajectory.q[0], fk(m.motion.trajectory.q[-1]), fk)

        j = join_lines(None if head is None else head.motion, on(head), head_valid, joint.motion, joint_valid,
                       None if tail is None else tail.motion, on(tail), tail_valid, self.limits, kind)
        return None if j is None else Motion("arm", kind, j, ", then ".join(m.label for m in parts), KINEMATIC, phase)

    def _carry(self, mode: str):
        """The held stack's CarryLimit for a ``mode`` motion (tamp.motion.carry_limits.carry_limit_of):
        None in kinematic mode, without riders, or with ``friction_limited`` off."""
        from tamp.motion.carry_limits import carry_limit_of

        return carry_limit_of(self.world) if mode == PHYSICS and self.friction_limited else None

    def _stack_offsets(self) -> list[np.ndarray]:
        """The held object's and each rider's pose relative to the TCP."""
        g = self.world.grasp
        return [g.tcp_to_object, *g.riders.values()]

    def level_hold(self, mode: str) -> LevelHold | None:
        """What a physics arm motion keeps level: the held object's and its riders' axes, within
        the tilt the rider timing accepts (tamp.motion.carry_limits.allowed_tilt_sine); None
        when there is no carry limit (:meth:`_carry`)."""
        from tamp.motion.carry_limits import allowed_tilt_sine

        carry = self._carry(mode)
        if carry is None:
            return None
        return LevelHold(np.array([rel[:3, 2] for rel in self._stack_offsets()]), allowed_tilt_sine(carry))

    def _rider_timed(self, m, mode: str):
        """``m`` re-timed (stop at waypoints, slowed) so friction-held riders stay on the held
        object and every joint torque stays within its limit with the stack in the hand
        (tamp.motion.carry_limits.arm_carry_timing); unchanged without riders, or with
        ``friction_limited`` off (both bounds then). Raises RiderSlip or ArmOverload.

        Full-speed arm motions flung riders off: a plate's transfer above its slot slid its bowl
        30 mm onto the fingers (generated scene n12 H4 seed 8305)."""
        from dataclasses import replace

        from robots.kinematics import tcp_transform
        from tamp.motion.carry_limits import RiderSlipError, TorqueLimitError, arm_carry_timing

        carry = self._carry(mode)
        if carry is None:
            return m
        base = self.world.robot.base_pose()
        offsets = self._stack_offsets()

        def poses_at(q: np.ndarray) -> list[np.ndarray]:
            tcp = tcp_transform(q, base)
            return [tcp @ rel for rel in offsets]

        loads = self.world.held_loads()

        def torques_at(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
            return self.world.robot.joint_torques(q, dq, ddq, loads)

        try:
            traj, used = arm_carry_timing(m.path.waypoints, self.limits, carry, poses_at,
                                          torques_at=torques_at, torque_limits=self.world.config.torque)
        except TorqueLimitError as exc:
            raise ArmOverload(f"{m.kind}: {exc}") from exc
        except RiderSlipError as exc:
            raise RiderSlip(f"{m.kind}: {exc}") from exc
        return replace(m, trajectory=traj, limits=None if used is self.limits else used)

    def drive(self, goal: np.ndarray, is_valid, label: str, mode: str = KINEMATIC,
              phase: str = "main", sample: bool = True, sample_attempts: int = SAMPLE_ATTEMPTS) -> Motion | None:
        """SE(2) base motion to ``goal`` with the arm as it is (None if already there): the straight
        line, else round the table on a ring (tamp.skills.routes), else (``sample``) the sampling
        planner, ``sample_attempts`` rounds of doubling budget (tamp.motion.planning._ompl_solve).

        Blended timing (stop timing where the blend fails its checks or ruckig refuses it). Physics drives carry
        friction-held riders: their blend is slowed until the held object's acceleration, turns
        included, is within the stack's friction limit (tamp.motion.carry_limits; unbounded
        blends let riders slide 14-17 mm in 2 of 12 generated scenes)."""
        start = self.world.robot.base_pose()
        goal = np.asarray(goal, dtype=float).copy()
        goal[2] = wrap_angle(goal[2])
        d = goal - start
        d[2] = wrap_angle(d[2])
        if np.abs(d).max() < 1e-6:
            return None
        carry = self._carry(mode)
        m = plan_timed_base_motion(start, goal, is_valid, self.base_limits, self.base_bounds, self.planner,
                                   self.time_limit, blended=True, carry=carry, routes=self.routes,
                                   attempts=sample_attempts if sample else 0)
        self.world.set_robot(base=m.trajectory.q[-1])
        return Motion("base", "base", m, label, mode, phase)
