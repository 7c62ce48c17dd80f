"""`tamp export --format ros2-bag`: the bag, read back with rosbags, holds every CSV sample exactly,
the gripper commands and the run order of the manifest."""

import json
import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

import tamp.cli
from robots.kinematics import quat_to_yaw
from tamp.motion.rosbag_export import (
    ARM_TOPIC,
    BASE_TOPIC,
    EVENTS_TOPIC,
    GRIPPER_TOPIC,
    typestore,
)
from tamp.motion.trajectory_file import read_trajectory_file


def read_bag(path):
    """(topic, stamp ns, message) in bag order."""
    with AnyReader([path], default_typestore=typestore()) as reader:
        return [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]


@pytest.fixture(scope="module")
def bag(exported_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("bag") / "run_bag"
    assert tamp.cli.main(["export", str(exported_run), "--format", "ros2-bag", "-o", str(out)]) == 0
    return out, read_bag(out)


def test_every_bag_point_equals_the_csv_row(exported_run, bag):
    _, messages = bag
    events = json.loads((exported_run / "manifest.json").read_text())["events"]
    motions = [e for e in events if "csv" in e]
    trajectories = [m for topic, _, m in messages if topic in (ARM_TOPIC, BASE_TOPIC)]
    assert len(trajectories) == len(motions) > 0
    for entry, msg in zip(motions, trajectories, strict=True):
        csv = read_trajectory_file(exported_run / entry["csv"])
        assert len(msg.points) == len(csv.t)
        stamps = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points])
        np.testing.assert_allclose(stamps, csv.t, rtol=0, atol=1e-12)
        if entry["type"] == "arm_trajectory":
            assert list(msg.joint_names) == [f"panda_joint{i}" for i in range(1, 8)]
            for name, col in (("positions", csv.q), ("velocities", csv.dq), ("accelerations", csv.ddq)):
                got = np.array([getattr(p, name) for p in msg.points])
                assert np.array_equal(got, col), (entry["csv"], name)
        else:
            assert list(msg.joint_names) == ["base"] and msg.header.frame_id == "odom"
            tf = [p.transforms[0] for p in msg.points]
            assert np.array_equal([[t.translation.x, t.translation.y] for t in tf], csv.q[:, :2])
            yaws = [quat_to_yaw((t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w)) for t in tf]
            np.testing.assert_allclose(yaws, csv.q[:, 2], rtol=0, atol=1e-12)
            vel = np.array([[p.velocities[0].linear.x, p.velocities[0].linear.y, p.velocities[0].angular.z]
                            for p in msg.points])
            acc = np.array([[p.accelerations[0].linear.x, p.accelerations[0].linear.y,
                             p.accelerations[0].angular.z] for p in msg.points])
            assert np.array_equal(vel, csv.dq) and np.array_equal(acc, csv.ddq)


def test_gripper_commands_and_run_order_follow_the_manifest(exported_run, bag):
    _, messages = bag
    events = json.loads((exported_run / "manifest.json").read_text())["events"]
    logged = [json.loads(m.data) for topic, _, m in messages if topic == EVENTS_TOPIC]
    assert [(e["index"], e["type"], e.get("label", "")) for e in logged] == \
        [(e["index"], e["type"], e.get("label", "")) for e in events]
    together = ("concurrent_with", "offset_s")  # a sequencer driven by this topic sees what runs alongside
    for got, want in zip(logged, events, strict=True):
        assert {k: got[k] for k in together if k in got} == pytest.approx({k: want[k] for k in together if k in want})
    grips = [e for e in events if e["type"] == "gripper"]
    cmds = [m for topic, _, m in messages if topic == GRIPPER_TOPIC]
    assert len(cmds) == len(grips) > 0
    for e, m in zip(grips, cmds, strict=True):
        assert m.position == pytest.approx(e["width"] / 2) and m.max_effort == (e.get("force") or 0.0)
    stamps = [t for _, t, _ in messages]
    assert stamps == sorted(stamps) and stamps[0] == 0
    # a trajectory starts after everything before it has run its course, or, marked as running
    # alongside a motion of the other group, at that motion's start plus its offset; never while
    # its own group still moves
    start, done, free, entry = {}, 0, {ARM_TOPIC: 0, BASE_TOPIC: 0}, None
    for topic, t, m in messages:
        if topic == EVENTS_TOPIC:
            entry = json.loads(m.data)
            continue
        if topic not in (ARM_TOPIC, BASE_TOPIC):
            continue
        e = events[entry["index"]]
        if "concurrent_with" in e:
            assert t == start[e["concurrent_with"]] + round(e["offset_s"] * 1e9)
        else:
            assert t >= done
        assert t >= free[topic]
        end = m.points[-1].time_from_start
        start[e["index"]], free[topic] = t, t + end.sec * 10**9 + end.nanosec
        done = max(done, free[topic])
    assert any("concurrent_with" in e for e in events)


def test_an_mcap_bag_holds_the_same_messages(exported_run, bag, tmp_path):
    out = tmp_path / "mcap_bag"
    assert tamp.cli.main(["export", str(exported_run), "--format", "ros2-bag", "--bag-storage", "mcap",
                          "-o", str(out)]) == 0
    assert list(out.glob("*.mcap"))
    mcap, sqlite = read_bag(out), bag[1]
    assert [(topic, t) for topic, t, _ in mcap] == [(topic, t) for topic, t, _ in sqlite]
    first = next(m for topic, _, m in mcap if topic == ARM_TOPIC)
    ref = next(m for topic, _, m in sqlite if topic == ARM_TOPIC)
    assert all(np.array_equal(a.positions, b.positions) for a, b in zip(first.points, ref.points, strict=True))
    assert not math.isnan(first.points[-1].positions[0])
