"""The docs' carry figure: the catalogue's tallest chain stacked, picked by its bottom object with
the pick skill and driven ``distance`` metres by the drive skill at the configured base limits, in
physics; prints the riders' largest slip. ``python -m tamp.skills.carry_demo 7``."""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CarryResult:
    """How a carried stack fared: drive duration, each rider's slip relative to the grasped object."""

    duration: float
    slips: dict[str, float]

    @property
    def max_slip(self) -> float:
        return max(self.slips.values(), default=0.0)


def carry_demo(distance: float = 7.0, height: int = 6) -> CarryResult:
    """Stack the first ``height`` objects of the tallest chain, pick the stack, drive it ``distance`` m."""
    from scenes.layout_sim import sim_layout
    from scenes.world import World
    from scenes.world_physics import settle
    from tamp.catalogue import CATALOGUE
    from tamp.execution.checks import rider_poses, stack_intact_records
    from tamp.execution.motion_steps import StepRunner
    from tamp.grasps import place_on_object
    from tamp.scene import Scene, SceneObject, SceneParams
    from tamp.skills import MotionPlanner, drive, pick

    chain = ["tray", "large_plate", "plate", "shallow_bowl", "bowl", "small_bowl", "cup", "lid"][:height]
    objects = tuple(SceneObject(f"{c}_0", c, (0.0, 0.0), CATALOGUE[c].mass) for c in chain)
    with World(sim_layout(Scene("carry", SceneParams(), objects), 0)) as world:
        ids = [o.id for o in objects]
        for low, up in zip(ids, ids[1:], strict=False):
            world.set_object_pose(up, place_on_object(world.object_pose(low), world.rest_height(world.category(low), world.category(up))))
            settle(world, 0.2)
        mp, runner = MotionPlanner(world), StepRunner(world)
        cmd = pick(world, mp, ids[0], riders=tuple(ids[1:]))
        if not cmd:
            raise RuntimeError(cmd.message())
        runner.execute(cmd)
        before = rider_poses(world)
        carry = drive(world, mp, world.robot.base_pose() + np.array([distance, 0.0, 0.0]), f"carry {distance} m")
        if not carry:
            raise RuntimeError(carry.message())
        t0 = runner.clock
        runner.execute(carry)
        duration = runner.clock - t0
        settle(world, 0.3)
        return CarryResult(duration, {c.object_id: c.value for c in stack_intact_records(world, before, "carry")})


if __name__ == "__main__":
    dist = float(sys.argv[1]) if len(sys.argv) > 1 else 7.0
    res = carry_demo(dist)
    print(f"carried {len(res.slips) + 1}-high stack {dist} m in {res.duration:.3f} s: "
          f"max slip {res.max_slip * 1000:.3f} mm, intact {res.max_slip <= 0.005}")
