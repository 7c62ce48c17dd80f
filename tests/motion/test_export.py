"""Export files round-trip, pass the validator, and a hand-corrupted file fails it precisely."""

import json

import numpy as np
import pytest

from robots.config import arm_limits, base_limits
from tamp.errors import TampInputError
from tamp.motion.export import GripperEvent, MotionSegment, csv_header, export_motion
from tamp.motion.timing import time_blended, time_stop_at_waypoints
from tamp.motion.trajectory_file import check_trajectory_file, read_trajectory_file

LIM = arm_limits()
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])
PATH = np.stack([READY, READY + [0.8, 0.3, -0.2, 0.4, 0.3, -0.2, 0.5], READY + [1.2, -0.1, 0.2, 0.2, 0.5, 0.1, -0.3]])


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    base = base_limits()
    base_traj = time_stop_at_waypoints(np.array([[0.0, 0.0, 0.0], [1.5, 0.5, 1.0]]), base)
    events = [
        MotionSegment("transit", time_blended(PATH, LIM), LIM, label="to plate_1"),
        GripperEvent("grasp", 0.02, 0.05, force=40.0, label="plate_1"),
        MotionSegment("retreat", time_stop_at_waypoints(PATH[::-1][:2], LIM.scaled(0.5)), LIM.scaled(0.5),
                      speed_scale=0.5),
        MotionSegment("base", base_traj, base),
        GripperEvent("release", 0.08, 0.05),
    ]
    manifest = export_motion(events, out, metadata={"scene": "test"})
    return out, manifest, events


def test_manifest_lists_events_in_order_with_metadata(exported):
    out, manifest, events = exported
    data = json.loads(manifest.read_text())
    assert data["format"] == "tamp-motion-export/1" and data["dt"] == 0.001
    kinds = [(e["type"], e.get("kind", e.get("action"))) for e in data["events"]]
    assert kinds == [("arm_trajectory", "transit"), ("gripper", "grasp"), ("arm_trajectory", "retreat"),
                     ("base_trajectory", "base"), ("gripper", "release")]
    assert data["events"][1]["force"] == 40.0 and data["events"][1]["epsilon"]["inner"] == 0.005
    assert data["limits"]["arm"]["jerk"] == LIM.jerk.tolist()
    assert data["speed_scale"] == [0.5, 1.0]
    assert data["events"][0]["timing"] == events[0].trajectory.timing
    assert data["metadata"] == {"scene": "test"}


def test_csv_and_json_round_trip_and_pass(exported):
    out, _, events = exported
    tr = events[0].trajectory
    for suffix in ("csv", "json"):
        path = out / f"000_transit.{suffix}"
        loaded, violation = check_trajectory_file(path)
        assert violation is None
        assert np.array_equal(loaded.q, tr.q)  # 17 significant digits: exact
        assert np.allclose(loaded.dq, tr.dq, atol=1e-10) and np.allclose(loaded.ddq, tr.ddq, atol=1e-9)
        assert loaded.duration == pytest.approx(tr.duration)
    assert (out / "000_transit.csv").read_text().splitlines()[0] == csv_header(7)
    assert csv_header(7).startswith("t,q1,q2") and csv_header(7).endswith("ddq6,ddq7")
    header = read_trajectory_file(out / "000_transit.json").header
    assert header["kind"] == "transit" and header["limits"]["names"][0] == "panda_joint1"
    point = json.loads((out / "000_transit.json").read_text())["points"][1]
    assert point["time_from_start"] == {"sec": 0, "nanosec": 1_000_000}


def test_base_trajectory_checks_against_base_limits(exported):
    out, _, _ = exported
    loaded, violation = check_trajectory_file(out / "003_base.json")
    assert violation is None and loaded.joint_names == base_limits().names
    assert check_trajectory_file(out / "003_base.csv")[1] is None


def _corrupt_csv(src, dst, row, col, value):
    lines = src.read_text().splitlines()
    fields = lines[row].split(",")
    fields[col] = value
    lines[row] = ",".join(fields)
    dst.write_text("\n".join(lines) + "\n")


def test_hand_corrupted_csv_fails_with_a_precise_message(exported, tmp_path):
    out, _, _ = exported
    src = out / "000_transit.csv"
    bad = tmp_path / "bad.csv"
    q2 = float(src.read_text().splitlines()[501].split(",")[2])
    _corrupt_csv(src, bad, 501, 2, repr(q2 + 0.01))  # sample 500, joint 2 jumps 10 mrad
    _, v = check_trajectory_file(bad)
    assert v is not None and v.joint == 1 and v.sample in (499, 500, 501)
    msg = v.message(0.001)
    assert "panda_joint2" in msg and "q2" in msg and f"sample {v.sample}" in msg and "limit" in msg


def test_position_past_the_datasheet_bound_is_named(exported, tmp_path):
    out, _, _ = exported
    data = json.loads((out / "000_transit.json").read_text())
    data["points"][300]["positions"][3] = 0.0  # joint 4 must stay below -0.0698
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    _, v = check_trajectory_file(bad)
    assert (v.quantity, v.joint, v.sample, v.value, v.limit) == ("position", 3, 300, 0.0, LIM.position_max[3])


def test_malformed_files_are_input_errors(exported, tmp_path):
    out, _, _ = exported
    src = out / "000_transit.csv"
    bad = tmp_path / "bad.csv"
    _corrupt_csv(src, bad, 10, 0, "0.0095")
    with pytest.raises(TampInputError, match="row 9 has t=0.0095"):
        check_trajectory_file(bad)
    _corrupt_csv(src, bad, 12, 5, "abc")
    with pytest.raises(TampInputError, match="line 13: 'abc' is not a number"):
        check_trajectory_file(bad)
    bad.write_text("time,a,b\n0,1,2\n")
    with pytest.raises(TampInputError, match="header"):
        check_trajectory_file(bad)
    with pytest.raises(TampInputError, match="no such file"):
        check_trajectory_file(tmp_path / "missing.csv")
    data = json.loads((out / "000_transit.json").read_text())
    del data["points"][4]["velocities"]
    bad_json = tmp_path / "bad.json"
    bad_json.write_text(json.dumps(data))
    with pytest.raises(TampInputError, match="point 4: 'velocities'"):
        check_trajectory_file(bad_json)


def test_the_manifest_lists_the_robots_limits_when_a_slowed_motion_comes_first(tmp_path):
    """A carry records slowed limits in its own header; the manifest's per-group limits are the
    loosest over the run's motions (the robot's), whichever motion comes first."""
    base = base_limits()
    path = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.3]])
    slowed = base.scaled(0.5, 0.2)
    export_motion([MotionSegment("base", time_stop_at_waypoints(path, slowed), slowed),
                   MotionSegment("base", time_stop_at_waypoints(path[::-1], base), base)], tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["limits"]["base"]["acceleration"] == pytest.approx(list(base.acceleration))
    assert manifest["limits"]["base"]["velocity"] == pytest.approx(list(base.velocity))
    first = read_trajectory_file(tmp_path / "000_base.json")
    assert first.header["limits"]["acceleration"] == pytest.approx(list(slowed.acceleration))
