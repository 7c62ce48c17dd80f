"""Write an exported run as a ROS 2 bag (rosbag2 folder, written with the pure-Python ``rosbags``).

Topics, one message per event, in run order, stamped with the program clock (0 at the start; a
motion's stamp is when it starts, a gripper command's when the previous motion has ended):

- ``/tamp/arm/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``): one arm motion,
  joints panda_joint1..7, one point per 1 ms sample (positions, velocities, accelerations,
  ``time_from_start``), exactly the CSV's rows; header.stamp 0 = "start when received".
- ``/tamp/base/trajectory`` (``trajectory_msgs/msg/MultiDOFJointTrajectory``): one base drive,
  joint ``base`` (the planar virtual joint odom -> base_link), one point per 1 ms sample:
  translation (x, y, 0) and the yaw as a quaternion about z; velocities and accelerations as
  Twists (linear x/y, angular z) in the odom frame, i.e. the CSV's dq / ddq columns.
- ``/tamp/gripper/command`` (``control_msgs/msg/GripperCommand``): position = half the opening
  width (one finger's travel, like panda_finger_joint1), max_effort = the grasp force (0 for a move).
- ``/tamp/events`` (``std_msgs/msg/String``): the manifest entry of every event as JSON (index,
  type, kind, label; ``concurrent_with`` / ``offset_s`` of a motion run alongside another; a
  gripper command's action, width, speed, force and epsilon), so the
  run order and the Franka Hand's own parameters travel with the bag.

A gripper command is given ``|width change| / speed`` seconds on the clock (from the open hand,
``max_width``) before the next motion's stamp.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robots.kinematics import yaw_to_quat
from tamp.motion.export import Event, GripperEvent, MotionSegment
from tamp.motion.program_clock import ProgramClock

ARM_TOPIC = "/tamp/arm/joint_trajectory"
BASE_TOPIC = "/tamp/base/trajectory"
GRIPPER_TOPIC = "/tamp/gripper/command"
EVENTS_TOPIC = "/tamp/events"
BASE_JOINT = "base"
BASE_FRAME = "odom"
BAG_STORAGES = ("sqlite3", "mcap")
BAG_VERSION = 8  # rosbag2 metadata version (rosbags writes 8 or 9)
GRIPPER_MSG = "float64 position\nfloat64 max_effort\n"  # control_msgs/msg/GripperCommand


def typestore():
    """ROS 2 Humble message types plus control_msgs/msg/GripperCommand (not in rosbags' stores)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(GRIPPER_MSG, "control_msgs/msg/GripperCommand"))
    return store


def _duration(types, ns: int):
    return types["builtin_interfaces/msg/Duration"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(types, frame: str = ""):
    return types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=frame)


def _arm_message(types, seg: MotionSegment):
    tr, point = seg.trajectory, types["trajectory_msgs/msg/JointTrajectoryPoint"]
    step = round(tr.dt * 1e9)
    empty = np.zeros(0)
    points = [point(positions=tr.q[k].copy(), velocities=tr.dq[k].copy(), accelerations=tr.ddq[k].copy(),
                    effort=empty, time_from_start=_duration(types, k * step)) for k in range(tr.samples)]
    return types["trajectory_msgs/msg/JointTrajectory"](header=_header(types), joint_names=list(seg.limits.names),
                                                        points=points)


def _base_message(types, seg: MotionSegment):
    tr = seg.trajectory
    vec, quat = types["geometry_msgs/msg/Vector3"], types["geometry_msgs/msg/Quaternion"]
    twist, transform = types["geometry_msgs/msg/Twist"], types["geometry_msgs/msg/Transform"]
    point = types["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"]
    step = round(tr.dt * 1e9)
    points = []
    for k in range(tr.samples):
        x, y, yaw = (float(v) for v in tr.q[k])
        qx, qy, qz, qw = yaw_to_quat(yaw)
        pose = transform(translation=vec(x=x, y=y, z=0.0), rotation=quat(x=qx, y=qy, z=qz, w=qw))
        vel = twist(linear=vec(x=float(tr.dq[k, 0]), y=float(tr.dq[k, 1]), z=0.0),
                    angular=vec(x=0.0, y=0.0, z=float(tr.dq[k, 2])))
        acc = twist(linear=vec(x=float(tr.ddq[k, 0]), y=float(tr.ddq[k, 1]), z=0.0),
                    angular=vec(x=0.0, y=0.0, z=float(tr.ddq[k, 2])))
        points.append(point(transforms=[pose], velocities=[vel], accelerations=[acc],
                            time_from_start=_duration(types, k * step)))
    return types["trajectory_msgs/msg/MultiDOFJointTrajectory"](header=_header(types, BASE_FRAME),
                                                                joint_names=[BASE_JOINT], points=points)


def _event_record(index: int, ev: Event) -> dict[str, Any]:
    if isinstance(ev, GripperEvent):
        return {"index": index, **ev.to_dict()}
    out = {"index": index, "type": "base_trajectory" if ev.kind == "base" else "arm_trajectory",
           "kind": ev.kind, "label": ev.label, "duration": ev.trajectory.duration,
           "samples": ev.trajectory.samples, "topic": BASE_TOPIC if ev.kind == "base" else ARM_TOPIC}
    if ev.concurrent_with is not None:  # as in the manifest: a sequencer reading this topic runs it alongside
        out.update(concurrent_with=ev.concurrent_with, offset_s=ev.offset_s)
    return out


def write_bag(
    events: Sequence[Event], path: str | Path, gripper_max_width: float, storage: str = "sqlite3",
    metadata: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``events`` as a rosbag2 folder at ``path`` (which must not exist); returns a summary."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    if storage not in BAG_STORAGES:
        raise ValueError(f"storage {storage!r}: use one of {', '.join(BAG_STORAGES)}")
    store = typestore()
    types = store.types
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    counts = {ARM_TOPIC: 0, BASE_TOPIC: 0, GRIPPER_TOPIC: 0, EVENTS_TOPIC: 0}
    program, width = ProgramClock(), float(gripper_max_width)  # in integer nanoseconds
    with Writer(Path(path), version=BAG_VERSION, storage_plugin=plugin) as writer:
        writer.set_custom_data("tamp.metadata", json.dumps(dict(metadata or {}), sort_keys=True))
        conns = {
            ARM_TOPIC: writer.add_connection(ARM_TOPIC, "trajectory_msgs/msg/JointTrajectory", typestore=store),
            BASE_TOPIC: writer.add_connection(BASE_TOPIC, "trajectory_msgs/msg/MultiDOFJointTrajectory",
                                              typestore=store),
            GRIPPER_TOPIC: writer.add_connection(GRIPPER_TOPIC, "control_msgs/msg/GripperCommand", typestore=store),
            EVENTS_TOPIC: writer.add_connection(EVENTS_TOPIC, "std_msgs/msg/String", typestore=store),
        }

        def put(topic: str, msg, stamp: int) -> None:
            writer.write(conns[topic], stamp, store.serialize_cdr(msg, msg.__msgtype__))
            counts[topic] += 1

        for index, ev in enumerate(events):
            start = program.start()
            if isinstance(ev, MotionSegment) and ev.concurrent_with is not None:
                # runs alongside that motion, from its offset (checked before writing)
                start = program.start(ev.concurrent_with, round(ev.offset_s * 1e9))
            put(EVENTS_TOPIC, types["std_msgs/msg/String"](data=json.dumps(_event_record(index, ev))), start)
            if isinstance(ev, GripperEvent):
                put(GRIPPER_TOPIC, types["control_msgs/msg/GripperCommand"](
                    position=ev.width / 2.0, max_effort=float(ev.force or 0.0)), start)
                program.wait(index, round(abs(width - ev.width) / ev.speed * 1e9) if ev.speed > 0 else 0)
                width = ev.width
                continue
            if ev.kind == "base":
                put(BASE_TOPIC, _base_message(types, ev), start)
            else:
                put(ARM_TOPIC, _arm_message(types, ev), start)
            program.run(index, "base" if ev.kind == "base" else "arm", start,
                        (ev.trajectory.samples - 1) * round(ev.trajectory.dt * 1e9))
    return {"bag": str(path), "storage": storage, "version": BAG_VERSION, "messages": counts,
            "program_s": program.now / 1e9}
