"""Stacks: the catalogue's tallest chain settles and passes the rest check, an off-centre placement
fails it, every rule-allowed pair rests, and a carried stack held only by friction survives a base
move at the configured limits (and slides when the acceleration is far beyond them)."""

import numpy as np
import pytest

from robots.limits import JointLimits
from scenes.world_physics import check_rest, settle
from tamp.catalogue import CATALOGUE, category_supports
from tamp.grasps import place_on_object

from .conftest import CHAIN, sim_scene


def _stack(world, chain, ids, seconds=0.3):
    """Place each object on the one below (centred, 1 mm clearance), settle, check; returns checks."""
    checks = []
    for low, up in zip(ids, ids[1:], strict=False):
        pose = place_on_object(world.object_pose(low), world.rest_height(world.category(low), world.category(up)))
        world.set_object_pose(up, pose)
        settle(world, seconds)
        checks.append(check_rest(world, up, low, placed=pose))
    return checks


def test_tallest_chain_settles_and_passes(make_world):
    assert len(CHAIN) == 8
    for low, up in zip(CHAIN, CHAIN[1:], strict=False):
        assert category_supports(CATALOGUE[low], CATALOGUE[up])
    world = make_world(sim_scene(CHAIN))
    ids = [f"{c}_0" for c in CHAIN]
    checks = _stack(world, CHAIN, ids)
    assert all(c.ok for c in checks), [c.reasons for c in checks if not c.ok]
    settle(world, 0.5)  # and the whole tower still stands
    for low, up in zip(ids, ids[1:], strict=False):
        assert check_rest(world, up, low).ok
    assert check_rest(world, ids[0], "table").ok


@pytest.mark.parametrize(("low", "up", "offset"), [("small_bowl", "cup", 0.045), ("cup", "lid", 0.03), ("box", "cup", 0.09)])
def test_off_centre_placement_fails_the_check(make_world, low, up, offset):
    world = make_world(sim_scene([low, up]))
    lo, uo = f"{low}_0", f"{up}_0"
    pose = place_on_object(world.object_pose(lo), world.rest_height(low, up))
    pose[0, 3] += offset
    pose[2, 3] += 0.03  # dropped from above the edge, not pushed into the wall
    world.set_object_pose(uo, pose)
    settle(world, 0.6)
    check = check_rest(world, uo, lo, placed=pose)
    assert not check.ok
    assert check.reasons


def test_every_rule_allowed_pair_rests(make_world):
    pairs = [(a, b) for a in CATALOGUE.values() for b in CATALOGUE.values() if a is not b and category_supports(a, b)]
    scene = sim_scene([c for a, b in pairs for c in (a.name, b.name)], seed=1)
    ids = [o.id for o in scene.objects]
    world = make_world(scene)
    placed = {}
    for k, (a, b) in enumerate(pairs):
        low, up = ids[2 * k], ids[2 * k + 1]
        placed[up] = place_on_object(world.object_pose(low), world.rest_height(a.name, b.name))
        world.set_object_pose(up, placed[up])
    settle(world, 0.3)
    bad = []
    for k, (a, b) in enumerate(pairs):
        low, up = ids[2 * k], ids[2 * k + 1]
        check = check_rest(world, up, low, placed=placed[up])
        if not check.ok:
            bad.append((a.name, b.name, check.reasons))
    assert len(pairs) > 50 and not bad


def _pick_up(world, oid):
    """Pick ``oid`` with everything resting on it (the pick skill, executed: physics close and lift)."""
    from tamp.execution.motion_steps import StepRunner
    from tamp.skills import Command, MotionPlanner, pick

    riders = tuple(world.stack_above(oid))
    cmd = pick(world, MotionPlanner(world), oid, riders=riders)
    assert isinstance(cmd, Command), cmd.message()
    StepRunner(world).execute(cmd)
    return cmd


def _carry(world, dx: float, limits=None) -> dict[str, float]:
    """Drive the base ``dx`` m along x (the drive skill, in physics) and settle; each rider's slip (m)."""
    from tamp.execution.checks import rider_poses, stack_intact_records
    from tamp.execution.motion_steps import StepRunner
    from tamp.skills import Command, MotionPlanner, drive

    mp = MotionPlanner(world)
    if limits is not None:  # timed at these limits, not slowed to the stack's friction limit
        mp.base_limits = limits
        mp.friction_limited = False
    before = rider_poses(world)
    cmd = drive(world, mp, world.robot.base_pose() + np.array([dx, 0.0, 0.0]), f"carry {dx} m")
    assert isinstance(cmd, Command), cmd.message()
    StepRunner(world).execute(cmd)
    settle(world, 0.3)
    return {c.object_id: c.value for c in stack_intact_records(world, before, "the drive")}


def test_carried_stack_survives_a_base_move_at_the_limits(make_world):
    chain = CHAIN[:6]  # tray .. small_bowl: 2.75 kg, within the Panda's 3 kg payload
    world = make_world(sim_scene(chain))
    ids = [f"{c}_0" for c in chain]
    assert all(c.ok for c in _stack(world, chain, ids, seconds=0.2))
    cmd = _pick_up(world, ids[0])
    assert cmd.grasp.stack and set(world.grasp.riders) == set(ids[1:])
    start = world.robot.base_pose()
    slips = _carry(world, 1.5)
    assert max(slips.values()) < 0.002, slips
    assert np.abs(world.robot.base_pose() - (start + [1.5, 0, 0])).max() < 2e-3


def test_loose_object_slides_when_accelerating_far_beyond_the_limits(make_world):
    world = make_world(sim_scene(["tray", "cup"]))
    assert all(c.ok for c in _stack(world, ["tray", "cup"], ["tray_0", "cup_0"], seconds=0.2))
    _pick_up(world, "tray_0")
    base = world.config.base
    violent = JointLimits(base.names, base.position_min, base.position_max, base.velocity * 2,
                         base.acceleration * 12, base.jerk * 100, "test: 12 m/s^2")
    slips = _carry(world, 1.0, limits=violent)
    assert max(slips.values()) > 0.01, slips


@pytest.mark.parametrize(("below", "kind"), [("cup", "side"), ("mug", "handle")])
def test_lidded_cup_is_carried_with_its_lid(make_world, below, kind):
    world = make_world(sim_scene([below, "lid"]))
    assert all(c.ok for c in _stack(world, [below, "lid"], [f"{below}_0", "lid_0"], seconds=0.2))
    cmd = _pick_up(world, f"{below}_0")
    assert cmd.grasp.kind == kind
    slips = _carry(world, 0.6)
    assert max(slips.values()) < 0.005, slips
