"""Bystander records: objects an action does not handle are recorded when they move, nudged or knocked."""

import numpy as np
import pytest

from tamp.execution.checks import BYSTANDER_TOL, KNOCKED_TOL, bystander_records


@pytest.fixture(scope="module")
def world():
    from scenes.layout_sim import generate_sim_scene
    from scenes.world import World

    w = World(generate_sim_scene(6, 3, 11))
    yield w
    w.close()


def _shift(world, oid, dx: float, tilt: float = 0.0) -> None:

    pose = world.object_pose(oid).copy()
    c, s = np.cos(tilt), np.sin(tilt)
    pose[:3, :3] = pose[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    pose[0, 3] += dx
    world.objects[oid].set_pose(world.client, pose)


def test_moved_bystanders_are_nudged_or_knocked_and_handled_objects_are_not_watched(world):
    ids = sorted(world.objects)
    before = world.object_poses()
    _shift(world, ids[0], 0.05)  # handled by the action: not a bystander
    _shift(world, ids[1], BYSTANDER_TOL / 2)  # jitter: not recorded
    _shift(world, ids[2], 0.01)  # nudged
    _shift(world, ids[3], KNOCKED_TOL + 0.03)  # knocked away
    _shift(world, ids[4], 0.006, tilt=0.5)  # tipped over where it stood
    try:
        records = {c.object_id: c for c in bystander_records(world, before, {ids[0]}, "action 3 (stack x)")}
        assert set(records) == {ids[2], ids[3], ids[4]}
        assert records[ids[2]].ok and records[ids[2]].reasons[0].startswith("nudged: moved 10.0 mm")
        assert not records[ids[3]].ok and "knocked: moved 50.0 mm" in records[ids[3]].reasons[0]
        assert not records[ids[4]].ok and "tilted 28.6 deg during action 3 (stack x)" in records[ids[4]].reasons[0]
        assert all(c.kind == "bystander" and c.target == "action 3 (stack x)" for c in records.values())
        assert bystander_records(world, world.object_poses(), (), "later") == []
        world.attach(ids[5], riders=[])  # a held object is not a bystander, however it moves
        try:
            before = world.object_poses()
            _shift(world, ids[5], 0.05)
            assert bystander_records(world, before, (), "carry") == []
        finally:
            world.detach()
    finally:
        world.reset()


@pytest.mark.parametrize("offset, ok", [(0.015, True), (0.025, False)])
def test_the_final_check_holds_a_slotted_object_to_the_slot_bound(world, offset, ok):
    """An object nudged in its slot by a later place (more than the 10 mm placement precision, less
    than SLOT_TOL) is delivered; beyond SLOT_TOL both the in-slot and the rest record fail."""
    from scenes.world_physics import CENTRE_TOL, settle
    from tamp.execution.checks import SLOT_TOL, final_records

    assert CENTRE_TOL < 0.015 < SLOT_TOL < 0.025
    oid = min(world.objects, key=lambda o: world.objects[o].spec.mass)
    x, y = world.layout.slots[oid]
    pose = world.object_pose(oid).copy()
    pose[:3, 3] = [x + offset, y, world.support_surface("cabinet")]
    try:
        world.set_object_pose(oid, pose)
        settle(world, 0.2)
        records = {c.kind: c for c in final_records(world, [(oid,)])}
        assert records["in_slot"].ok is ok and records["rest"].ok is ok
        assert records["in_slot"].value == pytest.approx(offset, abs=0.002)
    finally:
        world.reset()
