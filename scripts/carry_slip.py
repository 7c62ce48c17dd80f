"""Measure in PyBullet how far riders on a carried stack slip as a function of the base's acceleration,
the objects' friction and the stack's geometry (the data behind tamp.motion.carry_limits).

Each trial builds a world with one stack, holds its bottom object with the grasp constraint beside
the hand (the arm reaching forward as after a lift), lets the riders settle, then drives the base
2 m straight ahead (turning ``--turn`` rad on the way) in physics along a jerk-limited rest-to-rest
profile whose acceleration limit is the trial's, with the executor's cruise (the constant-velocity
stretch glides where the stack rests on the held object: scenes.world_physics.follow; ``--no-cruise``
steps it), settles 0.3 s and measures each rider's displacement relative to the held object
(the executor's stack-intact measure, tamp.execution.checks). Friction is set on every object
(PyBullet combines two bodies' friction as their product).

    python scripts/carry_slip.py --frictions 0.3 0.5 0.8 --accelerations 0.5 1 1.5 2 2.5 3 4 6 --json carry_slip.json

Prints one row per trial and, per stack and friction, the highest acceleration whose slip stayed
under the threshold and the lowest that exceeded it.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, dataclass

import numpy as np

STACKS: dict[str, tuple[str, ...]] = {
    "flat: plate on a tray": ("tray", "plate"),
    "nested: small bowl in a bowl on a plate": ("plate", "bowl", "small_bowl"),
    "tall: lid on a cup on a saucer": ("saucer", "cup", "lid"),
    "6-high chain": ("tray", "large_plate", "plate", "shallow_bowl", "bowl", "small_bowl"),
}
DRIVE_M = 2.0
SETTLE_S = 0.3
CARRY_TCP = (0.62, 0.0, 1.02)  # base-frame TCP while carrying (forward over the deck's front, above the table)


@dataclass(frozen=True)
class Trial:
    stack: str
    friction: float
    acceleration: float  # the profile's limit (m/s^2)
    peak_acceleration: float  # the held object's measured peak horizontal acceleration (m/s^2, 20 ms mean)
    duration_s: float
    max_slip_m: float
    turn: float = 0.0  # rad the base turned during the drive
    cruise: bool = True
    physics_steps: int = 0  # the drive's physics steps (glided ones not counted)


def _carry_world(categories, friction: float, time_step: float | None = None, solver_iterations: int | None = None,
                 solver_residual: float | None = None):
    """A world with the stack held beside the hand in free floor space; returns (world, bottom, riders).
    ``time_step``, ``solver_iterations``, ``solver_residual``: the physics settings (default: the world's)."""
    from robots.bullet import pb
    from robots.ik import solve_ik
    from robots.kinematics import base_transform, rot_x, transform
    from scenes.layout_sim import scene_from_categories
    from scenes.world import World
    from tamp.catalogue import CATALOGUE

    scene = scene_from_categories(categories, 0, "carry_slip")
    physics = {k: v for k, v in (("time_step", time_step), ("solver_iterations", solver_iterations),
                                 ("solver_residual", solver_residual)) if v is not None}
    world = World(scene, **physics)
    for ob in world.objects.values():
        for link in range(-1, pb.getNumJoints(ob.body, physicsClientId=world.client)):
            pb.changeDynamics(ob.body, link, lateralFriction=friction, physicsClientId=world.client)
    t = world.layout.table
    base = np.array([t.center[0] - DRIVE_M / 2, t.center[1] - t.size[1] / 2 - 2.5, 0.0])  # clear of the table
    tcp = base_transform(base) @ transform(rot_x(np.pi), CARRY_TCP)
    q = solve_ik(tcp, base, world.config.arm, seeds=[world.config.home]).q
    world.set_robot(base=base, arm=q, gripper=0.02)
    world.command(base=base, arm=q, gripper=0.02)
    ids = [f"{c}_0" for c in categories]  # one object per category in these stacks
    bottom = ids[0]
    reach = 0.5 * CATALOGUE[categories[0]].footprint  # the hand just beyond the bottom object's rim
    tcp_now = world.robot.tcp_transform()
    pose = transform(None, (tcp_now[0, 3] + reach + 0.02, tcp_now[1, 3], tcp_now[2, 3] - 0.03))
    world.set_object_pose(bottom, pose)
    for low, up in zip(ids, ids[1:], strict=False):
        lp = world.object_pose(low)
        world.set_object_pose(up, lp @ transform(None, (0.0, 0.0, world.rest_height(world.category(low), world.category(up)) + 0.001)))
    world.attach(bottom, riders=ids[1:])
    world.step(int(0.5 / world.time_step))  # riders settle on the held object
    return world, bottom, ids[1:]


def _rel(world, bottom, riders):
    inv = np.linalg.inv(world.object_pose(bottom))
    return {r: (inv @ world.object_pose(r))[:3, 3] for r in riders}


def run_trial(name: str, categories, friction: float, acceleration: float, time_step: float | None = None,
              solver_iterations: int | None = None, solver_residual: float | None = None, *, turn: float = 0.0,
              cruise: bool = True) -> Trial:
    """One carry (see the module docstring)."""
    from robots.config import base_limits
    from scenes.world_physics import follow
    from tamp.motion.carry_limits import scaled_base_limits
    from tamp.motion.timing import time_stop_at_waypoints

    world, bottom, riders = _carry_world(categories, friction, time_step, solver_iterations, solver_residual)
    try:
        before = _rel(world, bottom, riders)
        start = world.robot.base_pose()
        limits = scaled_base_limits(base_limits(), acceleration)
        traj = time_stop_at_waypoints(np.array([start, start + np.array([DRIVE_M, 0.0, turn])]), limits)
        arm = world.robot.arm_q()
        xy = []

        def sample(k: int) -> None:
            if k % 10 == 0:
                xy.append(world.object_pose(bottom)[:2, 3])

        stepped = world.physics_steps
        follow(world, traj.q, traj.dq, traj.dt, "base", hold_arm=arm, each=sample, cruise=cruise)
        stepped = world.physics_steps - stepped
        world.command(base=traj.q[-1], arm=arm)
        world.step(int(SETTLE_S / world.time_step))
        after = _rel(world, bottom, riders)
        slip = max(float(np.linalg.norm(after[r] - before[r])) for r in riders)
        p = np.array(xy)
        v = np.diff(p, axis=0) / 0.01
        a = np.linalg.norm(np.diff(v, axis=0) / 0.01, axis=1)
        peak = float(np.convolve(a, np.ones(2) / 2, mode="valid").max()) if len(a) > 2 else 0.0
        return Trial(name, friction, acceleration, peak, traj.duration, slip, turn, cruise, stepped)
    finally:
        world.close()


def main(argv=None) -> int:
    from tqdm import tqdm

    from tamp.execution.checks import SLIP_TOL

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frictions", type=float, nargs="+", default=[0.3, 0.5, 0.8])
    ap.add_argument("--accelerations", type=float, nargs="+", default=[0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0])
    ap.add_argument("--stacks", nargs="+", default=list(STACKS), help=f"any of: {'; '.join(STACKS)}")
    ap.add_argument("--time-step", type=float, help="physics step in s (default: the world's, scenes.world.DT)")
    ap.add_argument("--solver-iterations", type=int,
                    help="physics solver iterations per step (default: the world's, scenes.world.SOLVER_ITERATIONS)")
    ap.add_argument("--solver-residual", type=float,
                    help="the residual at which the solver stops iterating (default: the world's, scenes.world.SOLVER_RESIDUAL)")
    ap.add_argument("--turn", type=float, default=0.0, help="rad the base turns during the drive (default 0)")
    ap.add_argument("--no-cruise", action="store_true", help="step the constant-velocity stretch in physics too")
    ap.add_argument("--json", help="write every trial here")
    args = ap.parse_args(argv)
    bad = [s for s in args.stacks if s not in STACKS]
    if bad or any(not 0 < f <= 2 for f in args.frictions) or any(a <= 0 for a in args.accelerations) \
            or (args.time_step is not None and not 0 < args.time_step <= 0.01) \
            or (args.solver_iterations is not None and not 1 <= args.solver_iterations <= 1000) \
            or (args.solver_residual is not None and not 0 < args.solver_residual <= 1) or abs(args.turn) > 2 * np.pi:
        print(f"error: stacks must be among {list(STACKS)}, frictions in (0, 2], accelerations > 0, "
              "--time-step in (0, 0.01] s, --solver-iterations in 1-1000, --solver-residual in (0, 1], |--turn| <= 2 pi",
              file=sys.stderr)
        return 2
    jobs = [(s, f, a) for s in args.stacks for f in args.frictions for a in sorted(args.accelerations)]
    trials = [run_trial(s, STACKS[s], f, a, args.time_step, args.solver_iterations, args.solver_residual,
                        turn=args.turn, cruise=not args.no_cruise)
              for s, f, a in tqdm(jobs, file=sys.stderr, desc="carries")]
    print(f"{'stack':42s} {'mu':>4s} {'a lim':>6s} {'a peak':>7s} {'slip mm':>8s} {'steps':>6s}")
    for t in trials:
        print(f"{t.stack:42s} {t.friction:4.2f} {t.acceleration:6.2f} {t.peak_acceleration:7.2f} {t.max_slip_m * 1000:8.2f}"
              f" {t.physics_steps:6d}")
    print(f"\nper stack and friction (slip threshold {SLIP_TOL * 1000:.0f} mm; mu_eff = mu^2, PyBullet's product):")
    for s in args.stacks:
        for f in args.frictions:
            rows = [t for t in trials if t.stack == s and t.friction == f]
            ok = [t.acceleration for t in rows if t.max_slip_m <= SLIP_TOL]
            bad_a = [t.acceleration for t in rows if t.max_slip_m > SLIP_TOL]
            print(f"  {s:42s} mu {f:.2f} (mu_eff g = {f * f * 9.81:.2f} m/s^2): highest ok "
                  f"{max(ok) if ok else '-'}, lowest slipping {min(bad_a) if bad_a else '-'}")
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, [asdict(t) for t in trials])
    return 0


if __name__ == "__main__":
    sys.exit(main())
