"""Joint limits: the robot config's arm is Franka's datasheet, limits scale like a slower replay, and
limits files round-trip or fail with a clear error."""

import json

import numpy as np
import pytest

from robots.config import arm_limits, base_limits, load_robot_config
from robots.limits import JointLimits, load_limits_json
from tamp.errors import TampInputError


def test_arm_limits_are_franka_not_urdf():
    lim = arm_limits()
    assert lim.dof == 7 and lim.names[0] == "panda_joint1"
    assert lim.position_max[0] == pytest.approx(2.8973)  # the URDF says 2.9671
    assert lim.position_max[3] == pytest.approx(-0.0698)
    assert lim.jerk[1] == pytest.approx(3750.0)
    assert lim.acceleration[1] == pytest.approx(7.5)


def test_arm_and_base_limits_are_the_robot_configs():
    cfg = load_robot_config()
    for got, ref in ((arm_limits(), cfg.arm), (base_limits(), cfg.base)):
        assert got.names == ref.names and got.wrap == ref.wrap and got.source == ref.source
        for name in ("position_min", "position_max", "velocity", "acceleration", "jerk"):
            assert np.array_equal(getattr(got, name), getattr(ref, name)), name


def test_speed_scale_scales_derivatives_by_powers():
    ref = arm_limits()
    lim = ref.scaled(0.5)
    assert np.allclose(lim.velocity, ref.velocity * 0.5)
    assert np.allclose(lim.acceleration, ref.acceleration * 0.25)
    assert np.allclose(lim.jerk, ref.jerk * 0.125)
    assert np.allclose(lim.position_max, ref.position_max)
    with pytest.raises(TampInputError):
        ref.scaled(1.5)


def test_dict_round_trip_and_bad_limits_rejected():
    lim = arm_limits()
    back = JointLimits.from_dict(lim.to_dict())
    assert np.array_equal(back.jerk, lim.jerk) and back.names == lim.names
    bad = lim.to_dict()
    bad["velocity"] = bad["velocity"][:6]
    with pytest.raises(TampInputError, match="velocity"):
        JointLimits.from_dict(bad)
    del bad["jerk"]
    with pytest.raises(TampInputError, match="jerk"):
        JointLimits.from_dict(bad)


def test_base_limits_come_from_the_robot_config_with_yaw_wrapping():
    base = base_limits()
    assert base.dof == 3 and base.wrap == (False, False, True)
    assert np.all(base.velocity > 0) and base.source


def test_limits_file_round_trip_and_clear_errors(tmp_path):
    path = tmp_path / "arm.json"
    path.write_text(json.dumps(arm_limits().scaled(0.5).to_dict()))
    assert np.allclose(load_limits_json(path).velocity, arm_limits().velocity * 0.5)
    with pytest.raises(TampInputError, match="no such limits file"):
        load_limits_json(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(TampInputError, match="not valid JSON"):
        load_limits_json(bad)
    bad.write_text("[1, 2]")
    with pytest.raises(TampInputError, match="must be a JSON object"):
        load_limits_json(bad)
    with pytest.raises(TampInputError, match="no such robot config"):
        arm_limits(tmp_path / "nope.json")
