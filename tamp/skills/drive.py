"""The drive skill: tuck the arm if it is out (not with friction-held riders on board), then drive
the base to a pose (planned before moving); the tuck runs as the base sets off where the whole-body
sweep is free (tamp.skills.alongside)."""

from __future__ import annotations

import numpy as np

from tamp.motion.planning import PlanningFailure
from tamp.skills.alongside import run_alongside
from tamp.skills.command import KINEMATIC, PHYSICS, Command, Infeasible, Motion
from tamp.skills.planner import MotionPlanner

HOME_TOL = 1e-4  # rad: an arm this close to home is there (physics holding it drifts by ~1e-6)


def at_home(world) -> bool:
    """Whether the arm stands at its tucked home configuration."""
    return bool(np.abs(world.robot.arm_q() - world.config.home).max() <= HOME_TOL)


def tuck(world, mp: MotionPlanner, label: str, mode: str = KINEMATIC, phase: str = "main") -> list[Motion]:
    """The arm home (no motion if it is there already): a transfer while it holds an object (what
    the run check expects of an arm motion that carries one), else a transit; raises PlanningFailure."""
    if at_home(world):
        return []
    kind = "transfer" if world.grasp is not None else "transit"
    return [mp.arm_to(world.config.home, mp.checker(), kind, label, mode, phase)]


def drive(world, mp: MotionPlanner, goal: np.ndarray, label: str) -> Command | Infeasible:
    """Tuck, then an SE(2) base motion to ``goal`` (physics, arm as it is, when friction-held riders are carried)."""
    mode = PHYSICS if world.grasp is not None and world.grasp.riders else KINEMATIC
    held = world.held
    with world.saved():
        try:
            # friction-held riders: drive with the arm as it is (a tuck would swing them off)
            steps = [] if mode == PHYSICS else tuck(world, mp, f"tuck before: {label}", mode)
            m = mp.drive(goal, mp.checker("base"), label, mode)
        except PlanningFailure as exc:
            return Infeasible("drive", f"{label}: {exc.reason}: {exc}", held)
        steps = run_alongside(world, steps + ([m] if m is not None else []))  # the tuck as the base sets off
    return Command("drive", held, tuple(steps), base=np.asarray(goal, float))
