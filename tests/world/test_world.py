"""The World: objects where the file says, deterministic rebuilds, snapshot/restore."""

import numpy as np
import pytest

from scenes.layout_sim import generate_sim_scene
from scenes.world_physics import settle
from tamp.scene import load_scene, save_scene

from .conftest import sim_scene


@pytest.fixture(scope="module")
def scene15():
    return generate_sim_scene(15, 6, 0)


def test_scene_file_loads_with_objects_where_it_says(tmp_path, make_world, scene15):
    path = save_scene(scene15, tmp_path / "s.json")
    world = make_world(load_scene(path), source=str(path))
    table_top = scene15.layout["table"]["height"]
    for o in scene15.objects:
        pose = world.object_pose(o.id)
        np.testing.assert_allclose(pose[:2, 3], o.position, atol=1e-9)
        assert pose[2, 3] == pytest.approx(table_top, abs=1e-3)
    settle(world, 0.2)
    for o in scene15.objects:  # and they stay there under physics
        pose = world.object_pose(o.id)
        assert np.linalg.norm(pose[:2, 3] - o.position) < 1e-3
        assert abs(pose[2, 3] - table_top) < 1e-3
    np.testing.assert_allclose(world.robot.base_pose(), scene15.layout["robot_start"], atol=1e-6)


def _state(world):
    poses = np.array([world.object_pose(i) for i in sorted(world.objects)])
    return poses, world.robot.arm_q(), world.robot.base_pose()


def test_rebuild_is_deterministic(make_world, scene15):
    a, b = make_world(scene15), make_world(scene15)
    settle(a, 0.2)
    settle(b, 0.2)
    for x, y in zip(_state(a), _state(b), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9, rtol=0)
    a.reset()
    settle(a, 0.2)
    for x, y in zip(_state(a), _state(b), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9, rtol=0)


def test_snapshot_restore_returns_every_pose(make_world):
    world = make_world(sim_scene(["plate", "cup", "tray"]))
    settle(world, 0.05)
    snap = world.snapshot()
    before = _state(world)
    world.set_robot(base=[0.4, -0.9, 1.0], arm=[0, 0, 0, -1.5, 0, 1.5, 0], gripper=0.01)
    world.set_object_pose("cup_0", np.eye(4))
    settle(world, 0.1)
    world.restore(snap)
    for x, y in zip(_state(world), before, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)
    assert world.time == snap.time
