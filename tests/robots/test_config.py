"""The robot limits config holds Franka's datasheet numbers (shared/facts.md) and rejects bad files."""

import json

import numpy as np
import pytest

from robots.config import DEFAULT_LIMITS_PATH, load_robot_config
from tamp.errors import TampInputError

# Franka "Limits for Panda" datasheet, copied from shared/facts.md (not from the URDF)
DATASHEET = {
    "position_min": [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    "position_max": [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    "velocity": [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100],
    "acceleration": [15, 7.5, 10, 12.5, 15, 20, 20],
    "jerk": [7500, 3750, 5000, 6250, 7500, 10000, 10000],
}


def test_arm_limits_are_the_datasheet():
    cfg = load_robot_config()
    for key, values in DATASHEET.items():
        np.testing.assert_array_equal(getattr(cfg.arm, key), values, err_msg=key)
    assert cfg.arm.names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert "datasheet" in cfg.arm.source
    assert cfg.arm.contains(cfg.home)


def test_base_and_gripper_limits_have_sources():
    cfg = load_robot_config()
    assert cfg.base.names == ("base_x", "base_y", "base_yaw")
    assert np.all(cfg.base.velocity > 0) and np.all(cfg.base.acceleration > 0) and np.all(cfg.base.jerk > 0)
    assert cfg.base_wrap == (False, False, True)
    assert cfg.base.source and cfg.gripper.source
    assert cfg.gripper.max_width == pytest.approx(0.08)
    assert 0 < cfg.gripper.default_speed <= cfg.gripper.max_speed


def test_limits_file_is_readable_by_the_flat_joint_limits_format():
    data = json.loads(DEFAULT_LIMITS_PATH.read_text())
    for key in ("names", "position_min", "position_max", "velocity", "acceleration", "jerk", "source"):
        assert key in data  # robots.limits.JointLimits.from_dict reads these top-level keys


def test_urdf_joint_limits_match_the_config():
    import xml.etree.ElementTree as ET

    from robots.config import DEFAULT_URDF_PATH

    cfg = load_robot_config()
    root = ET.parse(DEFAULT_URDF_PATH).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    for k, name in enumerate(cfg.arm.names):
        lim = joints[name].find("limit")
        assert float(lim.get("lower")) == cfg.arm.position_min[k]
        assert float(lim.get("upper")) == cfg.arm.position_max[k]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("jerk"), "missing field 'jerk'"),
        (lambda d: d.__setitem__("position_min", [3.0] * 7), "position_min must be below"),
        (lambda d: d["base"].__setitem__("acceleration", [1.0, 0.0, 1.0]), "must be > 0"),
        (lambda d: d.__setitem__("velocity", [1.0] * 6), "need 7 finite numbers"),
        (lambda d: d.pop("gripper"), "needs 'base' and 'gripper'"),
        (lambda d: d.pop("torque"), "missing field 'torque'"),
    ],
)
def test_bad_config_is_a_clear_error(tmp_path, edit, message):
    data = json.loads(DEFAULT_LIMITS_PATH.read_text())
    edit(data)
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(data))
    with pytest.raises(TampInputError, match=message):
        load_robot_config(path)


def test_missing_config_file(tmp_path):
    with pytest.raises(TampInputError, match="no such robot config"):
        load_robot_config(tmp_path / "nope.json")
