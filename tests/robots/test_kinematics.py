"""The one angle-wrap, yaw and quaternion helpers (robots/kinematics.py) every layer uses."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.kinematics import (
    compose_poses,
    matrix_to_pose,
    matrix_to_quat,
    pose_to_matrix,
    quat_to_matrix,
    quat_to_yaw,
    rot_x,
    rot_z,
    transform,
    wrap_angle,
    yaw_of,
    yaw_to_quat,
)


def test_wrap_angle_keeps_angles_in_range_exactly_and_folds_the_rest():
    for a in (0.0, 0.1, -3.0, math.pi, -math.pi, 1e-17):
        assert wrap_angle(a) == a
    assert wrap_angle(1.5 * math.pi) == pytest.approx(-0.5 * math.pi, abs=1e-15)
    assert wrap_angle(-7.25 * math.pi) == pytest.approx(0.75 * math.pi, abs=1e-14)
    assert isinstance(wrap_angle(np.float64(4.0)), float)
    grid = np.linspace(-20.0, 20.0, 4001).reshape(4001, 1)
    w = wrap_angle(grid)
    assert w.shape == grid.shape and np.all(np.abs(w) <= math.pi)
    turns = (grid - w) / (2 * math.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-12)  # the same angle, whole turns away


def test_yaw_of_reads_a_pose_or_a_rotation():
    for y in np.linspace(-3.1, 3.1, 13):
        assert yaw_of(transform(rot_z(y), (1.0, 2.0, 3.0))) == pytest.approx(y, abs=1e-12)
        assert yaw_of(rot_z(y) @ rot_x(math.pi)) == pytest.approx(y, abs=1e-12)  # a top grasp turned by y


def test_yaw_quaternion_is_continuous_and_matches_the_rotation():
    for y in np.linspace(-6.2, 6.2, 25):
        q = yaw_to_quat(y)
        assert quat_to_yaw(q) == pytest.approx(y, abs=1e-12)  # unwrapped yaws come back as written
        assert np.allclose(quat_to_matrix(q), rot_z(y), atol=1e-12)


def test_pose_and_quaternion_round_trip():
    pose = transform(rot_z(2.5) @ rot_x(-1.0), (0.3, -0.2, 0.9))
    pos, quat = matrix_to_pose(pose)
    assert np.allclose(pose_to_matrix(pos, quat), pose, atol=1e-12)
    assert quat == matrix_to_quat(pose[:3, :3]) and quat[3] >= 0


_coord = st.floats(-3.0, 3.0, allow_nan=False)
_quat = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(lambda q: sum(v * v for v in q) > 1e-2)


@settings(max_examples=200, deadline=None)
@given(st.tuples(_coord, _coord, _coord), _quat, st.tuples(_coord, _coord, _coord), _quat)
def test_compose_poses_is_the_product_of_the_pose_matrices(p, q, op, oq):
    q, oq = (tuple(np.asarray(v) / np.linalg.norm(v)) for v in (q, oq))
    pos, orn = compose_poses(p, q, op, oq)
    np.testing.assert_allclose(pose_to_matrix(pos, orn), pose_to_matrix(p, q) @ pose_to_matrix(op, oq), atol=1e-12)
    assert abs(np.linalg.norm(orn) - 1.0) < 1e-12
