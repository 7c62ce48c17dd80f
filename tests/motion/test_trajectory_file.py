"""Reading trajectory files back is robust: every file of a multi-file check is reported (one line
per bad file), binary files, directories, bad stamps and headers that contradict the points are
input errors; positions at the limit far from the origin pass (float64 rounding slack)."""

import json

import numpy as np
import pytest

import tamp.cli
from robots.config import arm_limits, base_limits
from tamp.motion.export import MotionSegment, export_motion
from tamp.motion.limit_check import finite_differences, first_violation, rounding_slack
from tamp.motion.timing import time_stop_at_waypoints

LIM = arm_limits()
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])


def cli(capsys, *argv):
    code = tamp.cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path):
    traj = time_stop_at_waypoints(np.stack([READY, READY + 0.2]), LIM)
    export_motion([MotionSegment("transit", traj, LIM)], tmp_path)
    return tmp_path / "000_transit.csv", tmp_path / "000_transit.json"


def test_one_bad_file_does_not_stop_the_others(capsys, files, tmp_path):
    csv, js = files
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    binary = tmp_path / "blob.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    folder = tmp_path / "dir.csv"
    folder.mkdir()
    code, out, err = cli(capsys, "check-trajectory", str(broken), str(csv), str(binary), str(folder),
                         str(tmp_path / "missing.csv"), str(js))
    assert code == 2
    assert out.count(": ok,") == 2 and str(csv) in out and str(js) in out
    lines = err.splitlines()
    assert len(lines) == 4 and all(line.startswith("error: ") for line in lines)
    assert "not valid JSON" in lines[0]
    assert "not a text file" in lines[1] and "Traceback" not in err
    assert "is a directory" in lines[2] and f"--run {folder}" in lines[2]
    assert "no such file" in lines[3]
    code, out, _ = cli(capsys, "check-trajectory", "--json", str(broken), str(csv))
    rows = [json.loads(line) for line in out.splitlines()]
    assert code == 2 and [r["ok"] for r in rows] == [False, True] and "not valid JSON" in rows[0]["error"]


@pytest.mark.parametrize("stamp, message", [
    ({"sec": 0, "nanosec": -1000000}, "out of range"),
    ({"sec": -1, "nanosec": 999000000}, "out of range"),
    ({"sec": 0, "nanosec": 1e6}, "must be a whole number"),
    ({"sec": 0.0, "nanosec": 1000000}, "must be a whole number"),
    ({"sec": 0, "nanosec": True}, "must be a whole number"),
    ({"sec": 0, "nanosec": 1000000000}, "out of range"),
])
def test_bad_time_stamps_are_rejected(capsys, files, tmp_path, stamp, message):
    data = json.loads(files[1].read_text())
    data["points"][1]["time_from_start"] = stamp
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    code, out, err = cli(capsys, "check-trajectory", str(bad))
    assert code == 2 and not out and err.count("\n") == 1 and "point 1" in err and message in err


@pytest.mark.parametrize("key, value", [("samples", 10), ("dt", 0.002), ("duration", 99.0), ("samples", "many")])
def test_headers_that_contradict_the_points_are_rejected(capsys, files, tmp_path, key, value):
    data = json.loads(files[1].read_text())
    data["header"][key] = value
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    code, _, err = cli(capsys, "check-trajectory", str(bad))
    assert code == 2 and f"header {key} is {value!r}" in err and err.count("\n") == 1


@pytest.mark.parametrize("speed, accel", [(1.0, None), (0.25, 1.0)])
def test_a_base_drive_at_its_jerk_limit_six_metres_out_passes(speed, accel):
    """Issue 13: finite differences of positions near 6 m carry ~1e-5 m/s^3 of rounding (6e-5 was
    measured on a 37 s exported drive re-timed at 0.25 m/s and full acceleration)."""
    lim = base_limits().scaled(speed, accel) if speed < 1 else base_limits()
    path = np.array([[0.35, 0.5, 0.0], [0.35, 6.25, 0.0]])
    traj = time_stop_at_waypoints(path, lim)
    _, _, jerk = finite_differences(traj.q, traj.dt)
    over = np.abs(jerk[:, 1]).max() - lim.jerk[1]
    assert over < rounding_slack(traj.q, 3, traj.dt)[1]  # whatever rounding there is, the slack covers it
    assert first_violation(traj.q, traj.dq, traj.ddq, lim, traj.dt) is None
    bumped = traj.q.copy()
    bumped[5000, 1] += 1e-8  # 10 nm while cruising: a third difference of 3e-8 / dt**3 = 30 m/s^3
    hit = first_violation(bumped, None, None, lim, traj.dt)
    assert hit is not None and abs(hit.sample - 5000) <= 3  # at the velocity limit: velocity or jerk
