"""FK and IK of a world's arm at the robot's current base pose: the callables Cartesian planning takes.

One copy shared by ``tamp bench-motion`` and the executor (tamp.execution.motion_steps). The base
pose is read from the world on every call, so the callables follow the robot after a drive.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from robots.ik import IKFailure, IKSolution, solve_ik
from robots.kinematics import tcp_transform

STEP_ITERATIONS = 150  # damped least-squares iterations of one Cartesian IK step (robots.ik's default)
IK_LIMIT_MARGIN = 0.005  # rad: IK solutions keep this far inside the datasheet bounds (a pose above a place
# came out with joint 7 exactly at 2.8973, where a real arm's tracking error trips its limit reflex)


class WorldKinematics:
    """Forward and inverse kinematics of ``world``'s arm, IK inside its configured limits less a margin."""

    def __init__(self, world, step_iterations: int = STEP_ITERATIONS, margin: float = IK_LIMIT_MARGIN) -> None:
        self.world = world
        self.step_iterations = step_iterations
        arm = world.config.arm
        self.limits = replace(arm, position_min=arm.position_min + margin, position_max=arm.position_max - margin)

    def base(self) -> np.ndarray:
        return self.world.robot.base_pose()

    def fk(self, q: np.ndarray) -> np.ndarray:
        """TCP pose (4x4, world) of arm joints ``q`` at the current base."""
        return tcp_transform(q, self.base())

    def ik_step(self, pose: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        """IK from the previous Cartesian point only (no restarts: a restart would jump off the line)."""
        try:
            return solve_ik(pose, self.base(), self.limits, seeds=[seed], attempts=1,
                            iterations=self.step_iterations).q
        except IKFailure:
            return None

    def solve(self, pose: np.ndarray, seeds: Sequence[np.ndarray], is_valid: Callable[[np.ndarray], bool] | None,
              attempts: int, rng: np.random.Generator) -> IKSolution:
        """A valid IK solution at the current base (seeds first, then restarts from ``rng``); raises IKFailure."""
        return solve_ik(pose, self.base(), self.limits, seeds=list(seeds), is_valid=is_valid,
                        attempts=attempts, rng=rng)

    def ik(self, pose: np.ndarray, seeds: Sequence[np.ndarray], is_valid: Callable[[np.ndarray], bool] | None,
           attempts: int = 6) -> np.ndarray | None:
        """A valid IK solution with deterministic restarts (a fresh seed-0 generator per call), or None."""
        try:
            return self.solve(pose, seeds, is_valid, attempts, np.random.default_rng(0)).q
        except IKFailure:
            return None
