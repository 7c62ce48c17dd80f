"""Every catalogue category spawns with its catalogue mass and size; rest heights nest as designed."""

import numpy as np
import pybullet as pb
import pytest

from scenes.objects import object_pose, rest_height, spawn_object
from scenes.objects_geometry import body_spec
from tamp.catalogue import CATALOGUE


@pytest.fixture(scope="module")
def client():
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


def _aabb(client, body):
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
        a, b = pb.getAABB(body, link, physicsClientId=client)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    return lo, hi


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_category_spawns_with_catalogue_mass_and_size(client, name):
    cat = CATALOGUE[name]
    body = spawn_object(client, name, body_spec(name), object_pose(1.0, 2.0, 0.5, 0.0))
    links = range(-1, pb.getNumJoints(body.body, physicsClientId=client))
    mass = sum(pb.getDynamicsInfo(body.body, k, physicsClientId=client)[0] for k in links)
    assert mass == pytest.approx(cat.mass, rel=1e-9)
    lo, hi = _aabb(client, body.body)
    np.testing.assert_allclose(hi - lo, cat.size, atol=1e-6)
    assert lo[2] == pytest.approx(0.5, abs=1e-6)  # the object frame is the bottom centre
    frictions = {pb.getDynamicsInfo(body.body, k, physicsClientId=client)[1] for k in links}
    assert all(f == pytest.approx(cat.friction) for f in frictions)
    np.testing.assert_allclose(body.pose(client)[:3, 3], [1.0, 2.0, 0.5], atol=1e-9)
    pb.removeBody(body.body, physicsClientId=client)


def test_scene_weight_overrides_nominal_mass(client):
    body = spawn_object(client, "p", body_spec("plate", mass=0.55), object_pose(0, 0, 0))
    links = range(-1, pb.getNumJoints(body.body, physicsClientId=client))
    assert sum(pb.getDynamicsInfo(body.body, k, physicsClientId=client)[0] for k in links) == pytest.approx(0.55)


def test_pose_round_trip_with_yaw(client):
    body = spawn_object(client, "m", body_spec("mug"), object_pose(0, 0, 0))
    target = object_pose(0.3, -0.2, 0.9, 1.1)
    body.set_pose(client, target)
    np.testing.assert_allclose(body.pose(client), target, atol=1e-9)


@pytest.mark.parametrize(
    ("lower", "upper", "expected"),
    [
        ("tray", "large_plate", 0.006),  # on the tray's floor
        ("large_plate", "plate", 0.005),  # nested on the floor of the larger plate
        ("bowl", "mug", 0.005),  # the mug's handle clears the bowl's wall
        ("cup", "lid", 0.09 - 0.004),  # the lid's disc on the rim tabs, its plug inside
        ("mug", "lid", 0.10 - 0.004),
        ("box", "cup", 0.08),  # on the flat top
        ("pot", "box", 0.14),  # too wide for the well: the box's corners rest on the rim
    ],
)
def test_rest_heights(lower, upper, expected):
    assert rest_height(lower, upper) == pytest.approx(expected, abs=5e-5)
