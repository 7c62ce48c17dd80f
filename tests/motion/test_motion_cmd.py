"""`tamp check-trajectory`: exit 0 on a good file, 2 with the first violation named on a bad one."""

import json

import numpy as np
import pytest

import tamp.cli
from robots.config import arm_limits
from tamp.motion.export import MotionSegment, export_motion
from tamp.motion.timing import time_stop_at_waypoints

LIM = arm_limits()
READY = np.array([0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785])


@pytest.fixture(autouse=True)
def motion_commands(monkeypatch):
    if "tamp.commands.motion_cmd" not in tamp.cli.COMMAND_MODULES:
        monkeypatch.setattr(tamp.cli, "COMMAND_MODULES", (*tamp.cli.COMMAND_MODULES, "tamp.commands.motion_cmd"))


@pytest.fixture
def csv_file(tmp_path):
    traj = time_stop_at_waypoints(np.stack([READY, READY + 0.3]), LIM)
    export_motion([MotionSegment("transit", traj, LIM)], tmp_path)
    return tmp_path / "000_transit.csv"


def run(capsys, *argv):
    try:
        code = tamp.cli.main(list(argv))
    except SystemExit as exc:  # flags are refused while parsing (argparse exits 2 with one error line)
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_good_file_passes(capsys, csv_file):
    code, out, err = run(capsys, "check-trajectory", str(csv_file))
    assert code == 0 and "ok" in out and "within all limits" in out and not err
    code, out, _ = run(capsys, "check-trajectory", "--json", str(csv_file), str(csv_file.with_suffix(".json")))
    assert code == 0 and [json.loads(line)["ok"] for line in out.splitlines()] == [True, True]


def test_corrupted_file_exits_2_naming_joint_sample_value_and_limit(capsys, csv_file, tmp_path):
    lines = csv_file.read_text().splitlines()
    fields = lines[101].split(",")
    fields[7] = repr(float(fields[7]) + 0.02)  # q7 at sample 100 jumps 20 mrad: 20 rad/s
    lines[101] = ",".join(fields)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    code, out, err = run(capsys, "check-trajectory", str(bad))
    assert code == 2 and err.count("\n") == 1
    assert "panda_joint7 (q7) at sample 100" in err and "limit 2.61" in err and "velocity" in err
    code, out, _ = run(capsys, "check-trajectory", "--json", str(bad))
    v = json.loads(out)["violation"]
    assert code == 2 and (v["joint"], v["sample"]) == (7, 100) and v["limit"] == pytest.approx(2.61)


def test_bad_input_is_one_error_line(capsys, tmp_path):
    missing = tmp_path / "nope.csv"
    code, out, err = run(capsys, "check-trajectory", str(missing))
    assert code == 2 and err.startswith("error:") and "no such file" in err and err.count("\n") == 1
    (tmp_path / "x.txt").write_text("hello")
    code, _, err = run(capsys, "check-trajectory", str(tmp_path / "x.txt"))
    assert code == 2 and "use .csv or .json" in err
